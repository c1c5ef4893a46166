#include "planner/model/coupled_dynamics.hpp"

#include "planner/model/dynamics.hpp"
#include "planner/model/hertz.hpp"
#include "planner/model/passes.hpp"

namespace planner::model {
namespace {

constexpr int kLast = kNq - 1;

/// v_c and a_c from the motion pass at the solved qdd (A includes the base acceleration -g).
void contactPointMotion(const CoupledModel& model, CoupledData& data) noexcept {
  const RobotData& rd = data.robot;
  const Vec6 V = rd.V.col(kLast);
  const Vec6 A = rd.A.col(kLast) - passes::gravityAcceleration(model.robot);
  const Vec3 v_tip = spatial::pointVelocity(V, rd.tip_pos);
  data.v_c = spatial::pointVelocity(V, rd.contact_pos);
  // p_c = tip + r with r fixed in the world, so a_c = a_tip + alpha x r.
  data.a_c = spatial::pointVelocity(A, rd.contact_pos) + V.head<3>().cross(v_tip);
}

/// Partials of v_c and a_c with respect to q and qd (at fixed qdd). Moving joint j turns the
/// links above it: d V_n / d q_j = S_j x (V_n - V_j), d A_n / d q_j = S_j x (A_n - A_j) +
/// Sdot_j x (V_n - V_j), and the tip moves with the point velocity of S_j.
void contactPointMotionPartials(const CoupledModel& model, CoupledData& data) noexcept {
  const RobotData& rd = data.robot;
  const Vec3& r = model.robot.contact_offset;
  const Vec6 Vn = rd.V.col(kLast);
  const Vec6 An = rd.A.col(kLast);
  const Vec3 w = Vn.head<3>();
  const Vec3 alpha = An.head<3>();
  const Vec3 v_tip = spatial::pointVelocity(Vn, rd.tip_pos);
  for (int j = 0; j < kNq; ++j) {
    const Vec6 S = rd.S.col(j);
    const Vec6 dV_rel = Vn - rd.V.col(j);
    // q_j
    const Vec6 dVq = spatial::crossMotion(S, dV_rel);
    const Vec6 dAq = spatial::crossMotion(S, An - rd.A.col(j)) +
                     spatial::crossMotion(rd.Sdot.col(j), dV_rel);
    const Vec3 dp = spatial::pointVelocity(S, rd.tip_pos);
    const Vec3 dv_q = spatial::pointVelocity(dVq, rd.contact_pos) + w.cross(dp);
    const Vec3 dvtip_q = dv_q - dVq.head<3>().cross(r);
    data.dv_dq.col(j) = dv_q;
    data.da_dq.col(j) = spatial::pointVelocity(dAq, rd.contact_pos) + alpha.cross(dp) +
                        dVq.head<3>().cross(v_tip) + w.cross(dvtip_q);
    // qd_j
    const Vec6 dAqd = rd.Sdot.col(j) + spatial::crossMotion(S, dV_rel);
    const Vec3 dv_qd = spatial::pointVelocity(S, rd.contact_pos);
    const Vec3 dvtip_qd = dv_qd - S.head<3>().cross(r);
    data.dv_dqd.col(j) = dv_qd;
    data.da_dqd.col(j) = spatial::pointVelocity(dAqd, rd.contact_pos) +
                         S.head<3>().cross(v_tip) + w.cross(dvtip_qd);
  }
}

bool finite(const VecX& x, const VecU& u) { return x.allFinite() && u.allFinite(); }

ModelStatus solveAndMove(const CoupledModel& model, CoupledData& data, const VecX& x,
                         const VecU& u) noexcept {
  const ModelStatus st =
      forwardDynamics(model.robot, data.robot, positions(x), velocities(x), u, force(x));
  if (st != ModelStatus::kOk) return st;
  passes::motionPass(model.robot, data.robot, velocities(x), data.robot.qdd, true);
  contactPointMotion(model, data);
  return ModelStatus::kOk;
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
  Da_dx.setZero();
  Dv_dx.setZero();
  Da_du.setZero();
}

ModelStatus continuousDynamics(const CoupledModel& model, CoupledData& data, const VecX& x,
                               const VecU& u, VecX& xdot) noexcept {
  if (!finite(x, u)) return ModelStatus::kNonFinite;
  const ModelStatus st = solveAndMove(model, data, x, u);
  if (st != ModelStatus::kOk) return st;
  forceRate(model.contact, data.v_c, data.a_c, force(x), data.rate);
  xdot << velocities(x), data.robot.qdd, data.rate.Fdot;
  return ModelStatus::kOk;
}

ModelStatus step(const CoupledModel& model, CoupledData& data, const VecX& x, const VecU& u,
                 VecX& x_next) noexcept {
  if (!finite(x, u)) return ModelStatus::kNonFinite;
  const ModelStatus st = solveAndMove(model, data, x, u);
  if (st != ModelStatus::kOk) return st;
  const double dt = model.dt;
  const Vec3 v_next = data.v_c + dt * data.a_c;
  forceRate(model.contact, v_next, data.a_c, force(x), data.rate);
  const VecQ qd_next = velocities(x) + dt * data.robot.qdd;
  x_next << positions(x) + dt * qd_next, qd_next, force(x) + dt * data.rate.Fdot;
  return ModelStatus::kOk;
}

ModelStatus stepLinearization(const CoupledModel& model, CoupledData& data, const VecX& x,
                              const VecU& u, VecX& x_next, MatXX& A, MatXU& B) noexcept {
  if (!finite(x, u)) return ModelStatus::kNonFinite;
  RobotData& rd = data.robot;
  const ModelStatus st = forwardDynamicsDerivatives(model.robot, rd, positions(x), velocities(x),
                                                    u, force(x));
  if (st != ModelStatus::kOk) return st;
  // forwardDynamicsDerivatives leaves the motion pass at the solved qdd.
  contactPointMotion(model, data);
  contactPointMotionPartials(model, data);

  const double dt = model.dt;
  const Jac3 Jp = rd.J.topRows<3>();
  constexpr int q0 = 0, v0 = kNq, f0 = 2 * kNq;
  data.Da_dx.middleCols<kNq>(q0).noalias() = data.da_dq + Jp * rd.dqdd_dq;
  data.Da_dx.middleCols<kNq>(v0).noalias() = data.da_dqd + Jp * rd.dqdd_dqd;
  data.Da_dx.middleCols<kNf>(f0).noalias() = Jp * rd.dqdd_dF;
  data.Da_du.noalias() = Jp * rd.dqdd_dtau;
  // v_c+ = v_c + dt a_c
  data.Dv_dx.middleCols<kNq>(q0) = data.dv_dq;
  data.Dv_dx.middleCols<kNq>(v0) = data.dv_dqd;
  data.Dv_dx.middleCols<kNf>(f0).setZero();
  data.Dv_dx += dt * data.Da_dx;

  const Vec3 v_next = data.v_c + dt * data.a_c;
  ForceRate& fr = data.rate;
  forceRate(model.contact, v_next, data.a_c, force(x), fr);

  const VecQ qd_next = velocities(x) + dt * rd.qdd;
  x_next << positions(x) + dt * qd_next, qd_next, force(x) + dt * fr.Fdot;

  // Rows of qd+ = qd + dt qdd and q+ = q + dt qd+.
  A.setZero();
  A.middleRows<kNq>(v0).middleCols<kNq>(q0) = dt * rd.dqdd_dq;
  A.middleRows<kNq>(v0).middleCols<kNq>(v0) = dt * rd.dqdd_dqd;
  A.middleRows<kNq>(v0).middleCols<kNf>(f0) = dt * rd.dqdd_dF;
  A.middleRows<kNq>(v0).middleCols<kNq>(v0).diagonal().array() += 1.0;
  A.middleRows<kNq>(q0) = dt * A.middleRows<kNq>(v0);
  A.middleRows<kNq>(q0).middleCols<kNq>(q0).diagonal().array() += 1.0;
  // Rows of F+ = F + dt Fdot(v_c+, a_c, F).
  A.middleRows<kNf>(f0).noalias() = dt * fr.dFdot_dv * data.Dv_dx;
  A.middleRows<kNf>(f0).noalias() += dt * fr.dFdot_da * data.Da_dx;
  A.middleRows<kNf>(f0).middleCols<kNf>(f0) += dt * fr.dFdot_dF;
  A.middleRows<kNf>(f0).middleCols<kNf>(f0).diagonal().array() += 1.0;

  B.middleRows<kNq>(v0) = dt * rd.dqdd_dtau;
  B.middleRows<kNq>(q0) = dt * B.middleRows<kNq>(v0);
  const Mat3 dFdot_du_lead = dt * fr.dFdot_dv + fr.dFdot_da;
  B.middleRows<kNf>(f0).noalias() = dt * dFdot_du_lead * data.Da_du;
  return ModelStatus::kOk;
}

double contactElasticEnergy(const ContactModel& contact, double F_n) noexcept {
  if (!(F_n > 0)) return 0.0;
  return 0.4 * F_n * hertz::indentation(F_n, contact.E_star, contact.R);
}

}  // namespace planner::model
