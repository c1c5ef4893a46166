#include "planner/model/contact_point_motion.hpp"

#include "planner/model/passes.hpp"

namespace planner::model {
namespace {
constexpr int kLast = kNq - 1;
}  // namespace

void contactPointMotion(const CoupledModel& model, CoupledData& data, const Vec6& A_n) noexcept {
  const RobotData& rd = data.robot;
  const Vec6 V = rd.V.col(kLast);
  const Vec6 A = A_n - passes::gravityAcceleration(model.robot);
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
    const Vec6 dAq =
        spatial::crossMotion(S, An - rd.A.col(j)) + spatial::crossMotion(rd.Sdot.col(j), dV_rel);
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
    data.da_dqd.col(j) =
        spatial::pointVelocity(dAqd, rd.contact_pos) + S.head<3>().cross(v_tip) + w.cross(dvtip_qd);
  }
}

}  // namespace planner::model
