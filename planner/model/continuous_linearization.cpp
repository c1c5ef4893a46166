#include "planner/model/continuous_linearization.hpp"

#include "planner/model/contact_point_motion.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/passes.hpp"

namespace planner::model {
namespace {

constexpr int kLast = kNq - 1;

}  // namespace

ModelStatus continuousLinearization(const CoupledModel& model, CoupledData& data, const VecX& x,
                                    const VecU& u, VecX& xdot, MatXX& A_c, MatXU& B_c) noexcept {
  if (!(x.allFinite() && u.allFinite())) return ModelStatus::kNonFinite;
  RobotData& rd = data.robot;
  const ContactModel& cm = model.contact;
  const Vec3& n = cm.n;
  const Vec3 F = force(x);
  const double F_n = n.dot(F);
  const Smoothed s_n = smoothPositive(F_n, cm.eps_F);
  const Vec3 F_arm = F + n * (s_n.value - F_n);
  // Leaves the motion pass at the solved qdd, which the contact point's motion reads.
  const ModelStatus st =
      forwardDynamicsDerivatives(model.robot, rd, positions(x), velocities(x), u, F_arm);
  if (st != ModelStatus::kOk) return st;
  contactPointMotion(model, data, rd.A.col(kLast));
  contactPointMotionPartials(model, data);
  forceRate(cm, data.v_c, data.a_c, F, data.rate);

  const Jac3 Jp = rd.J.topRows<3>();
  Mat3 Farm_F = Mat3::Identity();  // d F_arm / d F
  Farm_F.noalias() += (s_n.d1 - 1.0) * (n * n.transpose());
  const MatQ3 qdd_F = rd.dqdd_dF * Farm_F;

  // Total derivatives of a_c through qdd, then Fdot.
  Eigen::Matrix<double, 3, kNx> a_x;
  a_x.middleCols<kNq>(kStateQ) = data.da_dq;
  a_x.middleCols<kNq>(kStateQ).noalias() += Jp * rd.dqdd_dq;
  a_x.middleCols<kNq>(kStateQd) = data.da_dqd;
  a_x.middleCols<kNq>(kStateQd).noalias() += Jp * rd.dqdd_dqd;
  a_x.middleCols<kNf>(kStateF).noalias() = Jp * qdd_F;
  Eigen::Matrix<double, 3, kNu> a_u;
  a_u.noalias() = Jp * rd.dqdd_dtau;

  xdot.segment<kNq>(kStateQ) = velocities(x);
  xdot.segment<kNq>(kStateQd) = rd.qdd;
  xdot.segment<kNf>(kStateF) = data.rate.Fdot;

  A_c.middleRows<kNq>(kStateQ).setZero();
  A_c.middleRows<kNq>(kStateQ).middleCols<kNq>(kStateQd).setIdentity();
  A_c.middleRows<kNq>(kStateQd).middleCols<kNq>(kStateQ) = rd.dqdd_dq;
  A_c.middleRows<kNq>(kStateQd).middleCols<kNq>(kStateQd) = rd.dqdd_dqd;
  A_c.middleRows<kNq>(kStateQd).middleCols<kNf>(kStateF) = qdd_F;
  auto AF = A_c.middleRows<kNf>(kStateF);
  AF.noalias() = data.rate.dFdot_da * a_x;
  AF.middleCols<kNq>(kStateQ).noalias() += data.rate.dFdot_dv * data.dv_dq;
  AF.middleCols<kNq>(kStateQd).noalias() += data.rate.dFdot_dv * data.dv_dqd;
  AF.middleCols<kNf>(kStateF) += data.rate.dFdot_dF;

  B_c.middleRows<kNq>(kStateQ).setZero();
  B_c.middleRows<kNq>(kStateQd) = rd.dqdd_dtau;
  B_c.middleRows<kNf>(kStateF).noalias() = data.rate.dFdot_da * a_u;
  return ModelStatus::kOk;
}

}  // namespace planner::model
