#include "planner/ocp/cost.hpp"

#include "planner/model/kinematics.hpp"

namespace planner::ocp {
namespace {

using model::kNq;
using model::kStateF;
using model::kStateQ;
using model::kStateQd;

bool finite(const VecX& x, const KnotTarget& t) {
  return x.allFinite() && t.p_d.allFinite() && std::isfinite(t.F_d) && t.u_nom.allFinite();
}

/// The state terms (force, pose, velocity), weighted by `scale`; writes value, and with
/// options.derivatives lx, lxx, lxu.
void stateTerms(const model::CoupledModel& model, model::CoupledData& data, const CostWeights& w,
                double scale, const VecX& x, const KnotTarget& target, CostOptions options,
                CostDerivatives& out) noexcept {
  model::RobotData& rd = data.robot;
  const Vec3& n = model.contact.n;
  if (!options.kinematics_ready) model::forwardKinematics(model.robot, rd, model::positions(x));

  const Vec3 z = model::toolRotation(rd).col(2);
  const Vec3 r_p = rd.contact_pos - target.p_d;
  const Vec3 r_o = z + n;
  const double wp = scale * w.position, wo = scale * w.orientation;
  const double wf = scale * w.force, wv = scale * w.velocity;
  const double e_F = n.dot(model::force(x)) - target.F_d;
  const VecQ qd = model::velocities(x);

  out.value =
      wf * e_F * e_F + wp * r_p.squaredNorm() + wo * r_o.squaredNorm() + wv * qd.squaredNorm();
  if (!options.derivatives) return;

  // Pose residuals and their Jacobians in q: r_p = p_c - p_d, where p_c = tip + offset moves
  // with the tip centre (d p_c / d q_j = S_j.v + S_j.w x tip, not the contact Jacobian of the
  // tool's material point), and r_o = z + n with d z / d q_j = S_j.w x z.
  model::Jac3 Jz, Jp;
  for (int j = 0; j < kNq; ++j) {
    Jz.col(j) = rd.S.col(j).head<3>().cross(z);
    Jp.col(j) = model::spatial::pointVelocity(rd.S.col(j), rd.tip_pos);
  }
  out.lx.segment<kNq>(kStateQ).noalias() = 2.0 * (wp * Jp.transpose() * r_p);
  out.lx.segment<kNq>(kStateQ).noalias() += 2.0 * (wo * Jz.transpose() * r_o);
  out.lx.segment<kNq>(kStateQd) = 2.0 * wv * qd;
  out.lx.segment<model::kNf>(kStateF) = 2.0 * wf * e_F * n;

  out.lxx.setZero();
  out.lxx.block<kNq, kNq>(kStateQ, kStateQ).noalias() = 2.0 * wp * Jp.transpose() * Jp;
  out.lxx.block<kNq, kNq>(kStateQ, kStateQ).noalias() += 2.0 * wo * Jz.transpose() * Jz;
  out.lxx.block<kNq, kNq>(kStateQd, kStateQd).diagonal().setConstant(2.0 * wv);
  out.lxx.block<model::kNf, model::kNf>(kStateF, kStateF) = 2.0 * wf * n * n.transpose();
  out.lxu.setZero();
}

}  // namespace

CostWeights CostWeights::fromConfig() noexcept {
  namespace cc = config::cost;
  return {cc::kForce,
          cc::kPosition,
          cc::kOrientation,
          cc::kVelocity,
          Eigen::Map<const VecU>(cc::kTorque.data()),
          cc::kTerminalScale};
}

CostStatus stageCost(const model::CoupledModel& model, model::CoupledData& data,
                     const CostWeights& w, const VecX& x, const VecU& u, const KnotTarget& target,
                     CostDerivatives& out, CostOptions options) noexcept {
  if (!finite(x, target) || !u.allFinite()) return CostStatus::kNonFinite;
  stateTerms(model, data, w, 1.0, x, target, options, out);
  const VecU du = u - target.u_nom;
  out.value += du.dot(w.torque.cwiseProduct(du));
  if (!options.derivatives) return CostStatus::kOk;
  out.lu = 2.0 * w.torque.cwiseProduct(du);
  out.luu.setZero();
  out.luu.diagonal() = 2.0 * w.torque;
  return CostStatus::kOk;
}

CostStatus terminalCost(const model::CoupledModel& model, model::CoupledData& data,
                        const CostWeights& w, const VecX& x, const KnotTarget& target,
                        CostDerivatives& out, CostOptions options) noexcept {
  if (!finite(x, target)) return CostStatus::kNonFinite;
  stateTerms(model, data, w, w.terminal_scale, x, target, options, out);
  if (!options.derivatives) return CostStatus::kOk;
  out.lu.setZero();
  out.luu.setZero();
  return CostStatus::kOk;
}

}  // namespace planner::ocp
