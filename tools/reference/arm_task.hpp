#pragma once
// A ready arm task for tests and benchmarks: the arm pressed 3 N into the pad at the start of the
// configured circle (damped least-squares IK, tool normal to the pad), the torques that hold it
// there as the initial guess of every knot, and the circle's knots as the targets. Or a horizon
// problem from a measured state (a closed-loop run's): that state at a task time, the path's
// knots from there on the surface as it was measured, the torques holding that posture against
// the desired force as the guess.

#include <Eigen/Dense>
#include <memory>

#include "config/solver.hpp"
#include "config/task.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/hertz.hpp"
#include "planner/model/kinematics.hpp"
#include "planner/ocp/arm_admm.hpp"
#include "planner/reference/horizon.hpp"

namespace reference_task {

using namespace planner;
constexpr int kN = config::horizon::kKnots;
using Problem = ocp::ArmProblem<kN>;
using Solver = solver::Ilqr<model::kNx, model::kNu, kN>;

/// Damped least-squares IK from the nominal posture: the contact point at `target`, the tool
/// axis against the surface normal (config::ik caps, damping and tolerance).
inline model::VecQ pressedPosture(const model::CoupledModel& m, const model::Vec3& target) {
  model::RobotData d(m.robot);
  model::VecQ q = Eigen::Map<const model::VecQ>(config::task::kNominalPosture.data());
  for (int it = 0; it < config::ik::kIterations; ++it) {
    model::forwardKinematics(m.robot, d, q);
    model::contactJacobian(m.robot, d);
    model::Vec6 err;
    err.head<3>() = target - d.contact_pos;
    err.tail<3>() = model::toolRotation(d).col(2).cross(-m.contact.n);
    if (err.norm() < config::ik::kTolerance) break;
    const model::Mat6 JJt = d.J * d.J.transpose() + config::ik::kDamping * model::Mat6::Identity();
    q += d.J.transpose() * JJt.ldlt().solve(err);
  }
  return q;
}

/// The arm pressed 3 N into the pad at the circle's start, the torques that hold it there as
/// the initial guess, and the circle's knots as targets.
struct ArmTask {
  model::CoupledModel m = model::CoupledModel::fromConfig();
  std::unique_ptr<Problem> problem = std::make_unique<Problem>(m, ocp::CostWeights::fromConfig());
  std::unique_ptr<Solver> solver = std::make_unique<Solver>();
  Solver::Traj guess;
  reference::ReferenceHorizon<kN> ref;  ///< the circle's knots
  model::VecU hold;                     ///< the torques holding the start pose
  bool ok = false;                      ///< the reference sampled

  ArmTask() : ArmTask(reference::Path::fromConfig(reference::PathKind::kCircle)) {}

  /// The same start and guess on another path (e.g. a faster circle, where the contact
  /// constraint binds).
  explicit ArmTask(const reference::Path& path) {
    const reference::ForceProfile force =
        reference::ForceProfile::fromConfig(reference::ForceProfileKind::kConstant);
    model::RobotData d(m.robot);
    const double F0 = config::task::kNormalForce;
    const double depth = model::hertz::indentation(F0, m.contact.E_star, m.contact.R);
    const model::VecQ q = pressedPosture(m, path.sample(0).p - depth * m.contact.n);
    model::forwardKinematics(m.robot, d, q);
    const model::Jac3 Jp = model::contactJacobian(m.robot, d).topRows<3>();
    hold = model::gravityTorque(m.robot, d, q) - Jp.transpose() * (F0 * m.contact.n);
    guess.x[0].setZero();
    model::positions(guess.x[0]) = q;
    model::force(guess.x[0]) = F0 * m.contact.n;
    for (auto& u : guess.u) u = hold;
    rollOutGuess();
    ok = reference::sampleHorizon(path, force, 0.0, m.dt, ref) == reference::ReferenceStatus::kOk;
    for (std::size_t k = 0; k <= static_cast<std::size_t>(kN); ++k) {
      problem->targets[k] = ocp::pressedTarget(m, ref[k], hold);
    }
  }

  /// The horizon problem of the planner at task time t0 [s] from the measured state x0, the
  /// surface displaced by surface_offset [m] along its normal (as planner::mpc samples it).
  ArmTask(const reference::Path& path, const reference::ForceProfile& force, double t0,
          const model::VecX& x0, double surface_offset) {
    model::RobotData d(m.robot);
    const model::VecQ q = model::positions(x0);
    model::forwardKinematics(m.robot, d, q);
    const model::Jac3 Jp = model::contactJacobian(m.robot, d).topRows<3>();
    hold = model::gravityTorque(m.robot, d, q) - Jp.transpose() * (force.value(t0) * m.contact.n);
    guess.x[0] = x0;
    for (auto& u : guess.u) u = hold;
    rollOutGuess();
    ok = x0.allFinite() &&
         reference::sampleHorizon(path, force, t0, m.dt, ref) == reference::ReferenceStatus::kOk;
    for (std::size_t k = 0; k <= static_cast<std::size_t>(kN); ++k) {
      ref[k].path.p += surface_offset * m.contact.n;
      problem->targets[k] = ocp::pressedTarget(m, ref[k], hold);
    }
  }

 private:
  /// guess.x: the states the guess's controls roll out to (a failed step repeats the last).
  void rollOutGuess() {
    model::CoupledData d(m);
    for (std::size_t k = 0; k < static_cast<std::size_t>(kN); ++k) {
      if (model::step(m, d, guess.x[k], guess.u[k], guess.x[k + 1]) != model::ModelStatus::kOk) {
        guess.x[k + 1] = guess.x[k];
      }
    }
  }
};

}  // namespace reference_task
