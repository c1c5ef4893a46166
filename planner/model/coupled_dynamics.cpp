#include "planner/model/coupled_dynamics.hpp"

#include <cmath>

#include <Eigen/LU>

#include "planner/model/contact_point_motion.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/hertz.hpp"
#include "planner/model/passes.hpp"

namespace planner::model {
namespace {

constexpr int kLast = kNq - 1;
constexpr double kArmijo = config::integration::kFrictionArmijo;

bool finite(const VecX& x, const VecU& u) { return x.allFinite() && u.allFinite(); }

Mat3 tangentProjector(const Vec3& n) { return Mat3::Identity() - n * n.transpose(); }

/// The arm's dynamics at (q, qd, u) with no contact force (M, J, bias, qdd_free in data.robot),
/// then M^-1 J_p^T and J_p M^-1 J_p^T for the affine maps F -> qdd, F -> a_c.
ModelStatus solveFree(const CoupledModel& model, CoupledData& data, const VecX& x,
                      const VecU& u) noexcept {
  RobotData& rd = data.robot;
  const ModelStatus st =
      passes::solveForwardDynamics(model.robot, rd, positions(x), velocities(x), u, Vec3::Zero());
  if (st != ModelStatus::kOk) return st;
  Eigen::Matrix<double, kNq, 3, Eigen::RowMajor> Minv_Jt = rd.J.topRows<3>().transpose();
  passes::solveMassInPlace(rd, Minv_Jt);
  data.Minv_Jt = Minv_Jt;
  data.Lambda_inv.noalias() = rd.J.topRows<3>() * data.Minv_Jt;
  return ModelStatus::kOk;
}

/// End-of-step contact quantities for a trial friction force y (the arm feels
/// F_arm = n s(F_n) + y): a_c, v_c+, F_n+ = F_n - dt K_s(F_n) n.v_c+, Phi(F_n+, v_c+).
struct EndOfStep {
  Vec3 a, v;
  double F_n = 0;
  FrictionLaw law;
};

EndOfStep endOfStep(const CoupledModel& model, const CoupledData& data, const Vec3& a_free,
                    const Vec3& F_normal_arm, double F_n, const Stiffness& K,
                    const Vec3& y) noexcept {
  EndOfStep e;
  e.a = a_free + data.Lambda_inv * (F_normal_arm + y);
  e.v = data.v_c + model.dt * e.a;
  e.F_n = F_n - model.dt * K.K * model.contact.n.dot(e.v);
  e.law = frictionLaw(model.contact, e.F_n, e.v);
  return e;
}

/// d r / d y of the friction residual r(y) = y - P F - Phi(F_n+, v_c+) + Phi(F_n, v_c).
Mat3 residualJacobian(const CoupledModel& model, const CoupledData& data, const Stiffness& K,
                      const EndOfStep& e) noexcept {
  const double dt = model.dt;
  const Mat3 dv_dy = dt * data.Lambda_inv;
  const Eigen::RowVector3d dFn_dy = -dt * K.K * model.contact.n.transpose() * dv_dy;
  return Mat3::Identity() - e.law.dPhi_dFn * dFn_dy - e.law.dPhi_dv * dv_dy;
}

/// The contact laws of a solved step.
struct FrictionSolution {
  Smoothed s_n{};  ///< s(F_n) at the start
  Stiffness K{};   ///< K_s(F_n) at the start
  FrictionLaw start, end;
};

/// The friction channel integrated exactly over the step: F_t+ = F_t + Phi(end) - Phi(start),
/// the integral of d Phi / dt. Its end point depends on the friction the arm feels, so y = F_t+
/// is found by Newton's method on r(y) = y - P F - Phi(F_n+(y), v_c+(y)) + Phi(F_n, v_c),
/// globalised by backtracking on |r|. d r / d y = I + (positive semi-definite) (positive
/// definite) is never singular. On return data.robot.qdd, data.a_c belong to the solution, and
/// `sol` holds the contact laws at both ends of the step (the linearisation reuses them).
ModelStatus solveFriction(const CoupledModel& model, CoupledData& data, const VecX& x,
                          FrictionSolution& sol) noexcept {
  RobotData& rd = data.robot;
  const Vec3& n = model.contact.n;
  const Mat3 P = tangentProjector(n);
  const Vec3 F = force(x);
  const double F_n = n.dot(F);
  sol.s_n = smoothPositive(F_n, model.contact.eps_F);
  const Vec3 F_normal_arm = n * sol.s_n.value;
  sol.K = smoothedStiffness(model.contact, F_n);
  const Stiffness& K = sol.K;
  // Motion with the free acceleration; the force the arm feels enters a_c through Lambda_inv.
  // solveFree left the motion pass at qdd = 0, and A_n is affine in qdd: A_n(0) + S qdd.
  Vec6 A_n = rd.A.col(kLast);
  A_n.noalias() += rd.S * rd.qdd;
  contactPointMotion(model, data, A_n);
  const VecQ qdd_free = rd.qdd;
  const Vec3 a_free = data.a_c;
  sol.start = frictionLaw(model.contact, F_n, data.v_c);
  const Vec3& Phi_start = sol.start.Phi;
  auto residual = [&](const Vec3& y, EndOfStep& e) {
    e = endOfStep(model, data, a_free, F_normal_arm, F_n, K, y);
    return Vec3(y - P * F - e.law.Phi + Phi_start);
  };
  EndOfStep e;
  data.y = P * F;
  Vec3 r = residual(data.y, e);
  double r_norm = r.norm();
  for (data.newton_iterations = 0; r_norm > model.newton_tolerance; ++data.newton_iterations) {
    if (data.newton_iterations >= model.newton_iterations || !std::isfinite(r_norm)) {
      return ModelStatus::kNotConverged;
    }
    const Vec3 delta = -residualJacobian(model, data, K, e).partialPivLu().solve(r);
    double alpha = 1.0;
    EndOfStep e_trial;
    Vec3 r_trial = residual(data.y + delta, e_trial);
    for (int halving = 0; halving < model.line_search_halvings &&
                          !(r_trial.norm() <= (1.0 - kArmijo * alpha) * r_norm);
         ++halving) {
      alpha *= 0.5;
      r_trial = residual(data.y + alpha * delta, e_trial);
    }
    data.y += alpha * delta;
    e = e_trial;
    r = r_trial;
    r_norm = r.norm();
  }
  data.a_c = e.a;
  data.F_n_next = e.F_n;
  sol.end = e.law;
  rd.qdd = qdd_free + data.Minv_Jt * (F_normal_arm + data.y);
  return ModelStatus::kOk;
}

void writeNextState(const CoupledModel& model, CoupledData& data, const VecX& x,
                    VecX& x_next) noexcept {
  const double dt = model.dt;
  const VecQ qd_next = velocities(x) + dt * data.robot.qdd;
  x_next.segment<kNq>(kStateQ) = positions(x) + dt * qd_next;
  x_next.segment<kNq>(kStateQd) = qd_next;
  x_next.segment<kNf>(kStateF) = model.contact.n * data.F_n_next + data.y;
}

}  // namespace

CoupledModel CoupledModel::fromConfig() {
  const ContactModel contact = ContactModel::fromConfig();
  return {RobotModel::fromConfig(contact.n), contact, config::horizon::kDt};
}

CoupledData::CoupledData(const CoupledModel& model) : robot(model.robot) {
  rate = {Vec3::Zero(), Mat3::Zero(), Mat3::Zero(), Mat3::Zero()};
  v_c.setZero();
  a_c.setZero();
  dv_dq.setZero();
  dv_dqd.setZero();
  da_dq.setZero();
  da_dqd.setZero();
  y.setZero();
  Minv_Jt.setZero();
  Lambda_inv.setZero();
  F_n_next = 0;
  Ga_x.setZero();
  Gv_x.setZero();
  dy_dx.setZero();
  Ga_u.setZero();
  dy_du.setZero();
}

ModelStatus continuousDynamics(const CoupledModel& model, CoupledData& data, const VecX& x,
                               const VecU& u, VecX& xdot) noexcept {
  if (!finite(x, u)) return ModelStatus::kNonFinite;
  RobotData& rd = data.robot;
  const Vec3& n = model.contact.n;
  const Vec3 F = force(x);
  const double F_n = n.dot(F);
  const Vec3 F_arm = F + n * (smoothPositive(F_n, model.contact.eps_F).value - F_n);
  const ModelStatus st = forwardDynamics(model.robot, rd, positions(x), velocities(x), u, F_arm);
  if (st != ModelStatus::kOk) return st;
  passes::motionPass(model.robot, rd, velocities(x), rd.qdd, true);
  contactPointMotion(model, data, rd.A.col(kLast));
  forceRate(model.contact, data.v_c, data.a_c, F, data.rate);
  xdot.segment<kNq>(kStateQ) = velocities(x);
  xdot.segment<kNq>(kStateQd) = rd.qdd;
  xdot.segment<kNf>(kStateF) = data.rate.Fdot;
  return ModelStatus::kOk;
}

namespace {

/// The step itself, shared by step() and stepLinearization(): the free motion, the friction
/// solve, the next state; `sol` for the derivatives.
ModelStatus solveStep(const CoupledModel& model, CoupledData& data, const VecX& x, const VecU& u,
                      FrictionSolution& sol, VecX& x_next) noexcept {
  if (!finite(x, u)) return ModelStatus::kNonFinite;
  ModelStatus st = solveFree(model, data, x, u);
  if (st == ModelStatus::kOk) st = solveFriction(model, data, x, sol);
  if (st != ModelStatus::kOk) return st;
  writeNextState(model, data, x, x_next);
  return ModelStatus::kOk;
}

}  // namespace

ModelStatus step(const CoupledModel& model, CoupledData& data, const VecX& x, const VecU& u,
                 VecX& x_next) noexcept {
  FrictionSolution sol;
  return solveStep(model, data, x, u, sol, x_next);
}

ModelStatus stepLinearization(const CoupledModel& model, CoupledData& data, const VecX& x,
                              const VecU& u, VecX& x_next, MatXX& A, MatXU& B) noexcept {
  FrictionSolution sol;
  if (const ModelStatus st = solveStep(model, data, x, u, sol, x_next); st != ModelStatus::kOk) {
    return st;
  }

  // Derivatives of the arm at the solved acceleration, for the force F_arm it felt.
  RobotData& rd = data.robot;
  const ContactModel& cm = model.contact;
  const Vec3& n = cm.n;
  const Mat3 P = tangentProjector(n);
  const Smoothed& s_n = sol.s_n;
  const Vec3 F_arm = n * s_n.value + data.y;
  passes::derivativesAtSolution(model.robot, rd, velocities(x), F_arm);
  contactPointMotionPartials(model, data);

  const double dt = model.dt;
  const Jac3 Jp = rd.J.topRows<3>();
  const Eigen::RowVector3d nT = n.transpose();
  const Mat3 Ns = s_n.d1 * (n * nT);  // d F_arm / d F at fixed y
  const Stiffness& K = sol.K;
  const Vec3 v_next = data.v_c + dt * data.a_c;
  const FrictionLaw& end = sol.end;
  const FrictionLaw& start = sol.start;

  // Partials at fixed y (written _x, _u), and with respect to y (_y).
  // qdd and a_c:
  Eigen::Matrix<double, kNq, kNx> qdd_x;
  qdd_x.middleCols<kNq>(kStateQ) = rd.dqdd_dq;
  qdd_x.middleCols<kNq>(kStateQd) = rd.dqdd_dqd;
  qdd_x.middleCols<kNf>(kStateF).noalias() = rd.dqdd_dF * Ns;
  data.Ga_x.noalias() = Jp * qdd_x;
  data.Ga_x.middleCols<kNq>(kStateQ) += data.da_dq;
  data.Ga_x.middleCols<kNq>(kStateQd) += data.da_dqd;
  data.Ga_u.noalias() = Jp * rd.dqdd_dtau;
  // v_c+ = v_c + dt a_c:
  data.Gv_x = dt * data.Ga_x;
  data.Gv_x.middleCols<kNq>(kStateQ) += data.dv_dq;
  data.Gv_x.middleCols<kNq>(kStateQd) += data.dv_dqd;
  const Mat3 v_y = dt * data.Lambda_inv;
  // F_n+ = F_n - dt K(F_n) n.v_c+:
  Eigen::Matrix<double, 1, kNx> Fn_x = -dt * K.K * nT * data.Gv_x;
  Fn_x.middleCols<kNf>(kStateF) += (1.0 - dt * K.dK_dFn * n.dot(v_next)) * nT;
  const Eigen::Matrix<double, 1, kNu> Fn_u = -dt * K.K * nT * (dt * data.Ga_u);
  const Eigen::RowVector3d Fn_y = -dt * K.K * nT * v_y;
  // r = y - P F - Phi(F_n+, v_c+) + Phi(F_n, v_c):
  Eigen::Matrix<double, 3, kNx> r_x = -(end.dPhi_dFn * Fn_x + end.dPhi_dv * data.Gv_x);
  r_x.middleCols<kNq>(kStateQ).noalias() += start.dPhi_dv * data.dv_dq;
  r_x.middleCols<kNq>(kStateQd).noalias() += start.dPhi_dv * data.dv_dqd;
  r_x.middleCols<kNf>(kStateF).noalias() += start.dPhi_dFn * nT - P;
  const Eigen::Matrix<double, 3, kNu> r_u = -(end.dPhi_dFn * Fn_u + end.dPhi_dv * (dt * data.Ga_u));
  const Mat3 r_y = Mat3::Identity() - end.dPhi_dFn * Fn_y - end.dPhi_dv * v_y;
  // Implicit function theorem: dy = -r_y^-1 (r_x dx + r_u du). r_y is the Newton matrix of
  // solveFriction (never singular); its closed-form 3x3 inverse costs far less than LU solves
  // with matrix right-hand sides.
  const Mat3 minus_r_y_inv = -r_y.inverse();
  data.dy_dx.noalias() = minus_r_y_inv * r_x;
  data.dy_du.noalias() = minus_r_y_inv * r_u;

  // Total derivatives.
  Eigen::Matrix<double, kNq, kNx> Dqdd_x = qdd_x;
  Dqdd_x.noalias() += rd.dqdd_dF * data.dy_dx;
  Eigen::Matrix<double, kNq, kNu> Dqdd_u = rd.dqdd_dtau;
  Dqdd_u.noalias() += rd.dqdd_dF * data.dy_du;
  Eigen::Matrix<double, 1, kNx> DFn_x = Fn_x;
  DFn_x.noalias() += Fn_y * data.dy_dx;
  Eigen::Matrix<double, 1, kNu> DFn_u = Fn_u;
  DFn_u.noalias() += Fn_y * data.dy_du;

  A.middleRows<kNq>(kStateQd) = dt * Dqdd_x;
  A.middleRows<kNq>(kStateQd).middleCols<kNq>(kStateQd).diagonal().array() += 1.0;
  A.middleRows<kNq>(kStateQ) = dt * A.middleRows<kNq>(kStateQd);
  A.middleRows<kNq>(kStateQ).middleCols<kNq>(kStateQ).diagonal().array() += 1.0;
  A.middleRows<kNf>(kStateF).noalias() = n * DFn_x + data.dy_dx;

  B.middleRows<kNq>(kStateQd) = dt * Dqdd_u;
  B.middleRows<kNq>(kStateQ) = dt * B.middleRows<kNq>(kStateQd);
  B.middleRows<kNf>(kStateF).noalias() = n * DFn_u + data.dy_du;
  return ModelStatus::kOk;
}

double contactElasticEnergy(const ContactModel& contact, double F_n) noexcept {
  if (!(F_n > 0)) return 0.0;
  return 0.4 * F_n * hertz::indentation(F_n, contact.E_star, contact.R);
}

}  // namespace planner::model
