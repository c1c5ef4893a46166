// The model demo (the main job until the closed loop exists): the arm held pressed onto the
// configured pad, its gravity torques, tip pose and effective mass, the Hertz contact at the
// desired force, and one second of the planner's coupled discrete dynamics at that pose.

#include <Eigen/Dense>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "config/task.hpp"
#include "planner/model/coupled_dynamics.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/hertz.hpp"
#include "planner/model/kinematics.hpp"
#include "tools/reference/arm_task.hpp"

namespace {

using namespace planner::model;

void printVec(const char* name, const auto& v, const char* unit) {
  std::printf("  %-22s", name);
  for (int i = 0; i < v.size(); ++i) std::printf(" %9.4f", v[i]);
  std::printf("  %s\n", unit);
}

}  // namespace

int main(int argc, char** argv) {
  double F_d = config::task::kNormalForce;
  if (argc > 2 && std::string_view(argv[1]) == "--force") F_d = std::atof(argv[2]);
  if (!(F_d > 0)) {
    std::fprintf(stderr, "usage: model_demo [--force N]   (N > 0, default %.1f)\n",
                 config::task::kNormalForce);
    return 2;
  }
  const CoupledModel m = CoupledModel::fromConfig();
  const ContactModel& c = m.contact;
  RobotData d(m.robot);

  std::printf("Soft contact (Hertz, rigid sphere on the pad):\n");
  const double depth = hertz::indentation(F_d, c.E_star, c.R);
  const double a = hertz::contactRadius(depth, c.R);
  std::printf("  E* = %.0f Pa, R = %.1f mm, nu = %.2f, mu = %.4f, k_d = %.2f N s/m\n", c.E_star,
              c.R * 1e3, c.nu, c.mu, c.k_d);
  std::printf("  at F_n = %.2f N: indentation %.3f mm, contact radius %.3f mm, K = %.0f N/m,\n",
              F_d, depth * 1e3, a * 1e3, hertz::stiffness(F_d, c.E_star, c.R));
  std::printf("  mean pressure %.0f Pa, sigma_z(centre) = %.0f Pa, friction factor %.4f\n",
              hertz::meanPressure(F_d, a),
              hertz::surfaceStress(0.0, c.nu).sigma_z * hertz::meanPressure(F_d, a),
              hertz::frictionFactor(a, c.R, c.nu));

  const VecQ q = reference_task::pressedPosture(m, c.p_s - depth * c.n);
  forwardKinematics(m.robot, d, q);
  std::printf("\nArm held pressed at the pad point (%.3f, %.3f, %.3f) m:\n", c.p_s.x(), c.p_s.y(),
              c.p_s.z());
  printVec("q", q, "rad");
  printVec("tip centre", d.tip_pos, "m");
  printVec("contact point", d.contact_pos, "m");
  printVec("tool axis", toolRotation(d).col(2), "");
  printVec("gravity torque G(q)", gravityTorque(m.robot, d, q), "N m");
  forwardKinematics(m.robot, d, q);
  const Jac3 Jp = contactJacobian(m.robot, d).topRows<3>();
  const VecQ tau_press = -Jp.transpose() * (F_d * c.n);
  printVec("pressing torque", tau_press, "N m");
  const Mat3 Lambda = contactPointInertia(m.robot, d, q);
  std::printf("  effective mass along n  %.3f kg\n", 1.0 / c.n.dot(Lambda.inverse() * c.n));

  // One second of the planner's discrete dynamics, gravity compensated and pressing.
  CoupledData cd(m);
  VecX x = VecX::Zero();
  positions(x) = q;
  force(x) = F_d * c.n;
  double F_min = F_d, F_max = F_d;
  const int steps = static_cast<int>(1.0 / m.dt);
  for (int k = 0; k < steps; ++k) {
    forwardKinematics(m.robot, d, positions(x));
    const Jac3 J = contactJacobian(m.robot, d).topRows<3>();
    const VecU u = gravityTorque(m.robot, d, positions(x)) - J.transpose() * (F_d * c.n);
    VecX xn;
    if (step(m, cd, x, u, xn) != ModelStatus::kOk) {
      std::fprintf(stderr, "step %d failed\n", k);
      return 1;
    }
    x = xn;
    F_min = std::min(F_min, c.n.dot(force(x)));
    F_max = std::max(F_max, c.n.dot(force(x)));
  }
  std::printf(
      "\nCoupled model, %d steps of %.3f s holding the press: F_n in [%.4f, %.4f] N, "
      "|qd| = %.2e rad/s\n",
      steps, m.dt, F_min, F_max, velocities(x).norm());
  return 0;
}
