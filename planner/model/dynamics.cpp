#include "planner/model/dynamics.hpp"

#include <Eigen/LU>
#include <array>
#include <cmath>

#include "planner/model/kinematics.hpp"
#include "planner/model/passes.hpp"

namespace planner::model {
namespace passes {

void worldInertias(const RobotModel& model, RobotData& data) noexcept {
  for (std::size_t k = 0; k < static_cast<std::size_t>(kNq); ++k) {
    const BodyInertia& b = model.body[k];
    const Mat3& R = data.R[k];
    const Vec3 c = data.p[k] + R * b.com;
    spatial::Inertia& I = data.I_w[k];
    I.m = b.mass;
    I.h = b.mass * c;
    I.Io.noalias() = R * b.inertia_com * R.transpose();
    I.Io += b.mass * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
  }
}

void compositeInertias(RobotData& data) noexcept {
  data.I_c.back() = data.I_w.back();
  for (int i = kNq - 2; i >= 0; --i) {
    const auto k = static_cast<std::size_t>(i);
    spatial::Inertia& c = data.I_c[k];
    const spatial::Inertia& w = data.I_w[k];
    const spatial::Inertia& child = data.I_c[k + 1];
    c.m = w.m + child.m;
    c.h = w.h + child.h;
    c.Io = w.Io + child.Io;
  }
}

void motionPass(const RobotModel& model, RobotData& data, const VecQ& qd, const VecQ& qdd,
                bool with_gravity) noexcept {
  Vec6 v_prev = Vec6::Zero();
  Vec6 a_prev = with_gravity ? gravityAcceleration(model) : Vec6::Zero();
  for (int i = 0; i < kNq; ++i) {
    data.V.col(i) = v_prev + data.S.col(i) * qd[i];
    data.Sdot.col(i) = spatial::crossMotion(data.V.col(i), data.S.col(i));
    data.A.col(i) = a_prev + data.S.col(i) * qdd[i] + data.Sdot.col(i) * qd[i];
    v_prev = data.V.col(i);
    a_prev = data.A.col(i);
  }
}

void forcePass(RobotData& data, const Vec3& F, VecQ& tau) noexcept {
  Vec6 total = -spatial::wrenchAt(data.contact_pos, F);
  for (int i = kNq - 1; i >= 0; --i) {
    const spatial::Inertia& I = data.I_w[static_cast<std::size_t>(i)];
    const Vec6 v = data.V.col(i);
    data.f.col(i) = I.apply(data.A.col(i)) + spatial::crossForce(v, I.apply(v));
    total += data.f.col(i);
    tau[i] = data.S.col(i).dot(total);
  }
}

void crba(RobotData& data) noexcept {
  for (int j = 0; j < kNq; ++j) {
    const Vec6 Fj = data.I_c[static_cast<std::size_t>(j)].apply(data.S.col(j));
    for (int i = 0; i <= j; ++i) {
      data.M(i, j) = data.S.col(i).dot(Fj);
      data.M(j, i) = data.M(i, j);
    }
  }
}

}  // namespace passes

namespace {

/// Newton-Euler in link coordinates (Luh, Walker and Paul): joint axes are the local z, inertias
/// stay constant in their own frames, and only the angular velocity and the classical linear
/// acceleration of each link origin are propagated. Cheaper than the world-frame passes, which
/// the derivatives need; both are checked against KDL.
void rneaLinkFrames(const RobotModel& model, const VecQ& q, const VecQ& qd, const VecQ& qdd,
                    bool with_gravity, VecQ& tau) noexcept {
  std::array<Mat3, kNq> Rl;  // link i in link i-1
  std::array<Vec3, kNq> f, n;
  Vec3 w = Vec3::Zero(), dw = Vec3::Zero();
  Vec3 dv = with_gravity ? Vec3(-model.gravity) : Vec3::Zero();
  for (int i = 0; i < kNq; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Mat3& Rf = model.R_parent[k];
    const Vec3& p = model.p_parent[k];
    const double c = std::cos(q[i]);
    const double s = std::sin(q[i]);
    Rl[k].col(0) = c * Rf.col(0) + s * Rf.col(1);
    Rl[k].col(1) = c * Rf.col(1) - s * Rf.col(0);
    Rl[k].col(2) = Rf.col(2);
    const Mat3 RT = Rl[k].transpose();
    // Origin acceleration from the parent's motion, then the joint's own rate.
    dv = RT * (dv + dw.cross(p) + w.cross(w.cross(p)));
    const Vec3 w_in = RT * w;
    w = w_in;
    w.z() += qd[i];
    dw = RT * dw;
    dw.x() += w_in.y() * qd[i];  // w_in x (qd e_z)
    dw.y() -= w_in.x() * qd[i];
    dw.z() += qdd[i];
    const BodyInertia& b = model.body[k];
    const Vec3 a_com = dv + dw.cross(b.com) + w.cross(w.cross(b.com));
    f[k] = b.mass * a_com;
    n[k] = b.inertia_com * dw + w.cross(b.inertia_com * w) + b.com.cross(f[k]);
  }
  for (int i = kNq - 1; i >= 0; --i) {
    const auto k = static_cast<std::size_t>(i);
    tau[i] = n[k].z();
    if (i > 0) {
      const Vec3 f_parent = Rl[k] * f[k];
      f[k - 1] += f_parent;
      n[k - 1] += Rl[k] * n[k] + model.p_parent[k].cross(f_parent);
    }
  }
}

}  // namespace

const VecQ& rnea(const RobotModel& model, RobotData& data, const VecQ& q, const VecQ& qd,
                 const VecQ& qdd) noexcept {
  rneaLinkFrames(model, q, qd, qdd, true, data.tau);
  data.tau += model.armature.cwiseProduct(qdd);  // the rotors turn with their joints
  return data.tau;
}

const VecQ& gravityTorque(const RobotModel& model, RobotData& data, const VecQ& q) noexcept {
  rneaLinkFrames(model, q, VecQ::Zero(), VecQ::Zero(), true, data.g);
  return data.g;
}

const VecQ& coriolisTorque(const RobotModel& model, RobotData& data, const VecQ& q,
                           const VecQ& qd) noexcept {
  rneaLinkFrames(model, q, qd, VecQ::Zero(), false, data.cqd);
  return data.cqd;
}

const MatQ& massMatrix(const RobotModel& model, RobotData& data, const VecQ& q) noexcept {
  forwardKinematics(model, data, q);
  passes::worldInertias(model, data);
  passes::compositeInertias(data);
  passes::crba(data);
  data.M.diagonal() += model.armature;
  return data.M;
}

namespace passes {

ModelStatus solveForwardDynamics(const RobotModel& model, RobotData& data, const VecQ& q,
                                 const VecQ& qd, const VecQ& tau, const Vec3& F) noexcept {
  if (!(q.allFinite() && qd.allFinite() && tau.allFinite() && F.allFinite())) {
    return ModelStatus::kNonFinite;
  }
  forwardKinematics(model, data, q);
  passes::worldInertias(model, data);
  passes::compositeInertias(data);
  passes::crba(data);
  data.M.diagonal() += model.armature;
  contactJacobian(model, data);
  passes::motionPass(model, data, qd, VecQ::Zero(), true);
  passes::forcePass(data, F, data.tau);  // C qd + G - J_p^T F
  data.llt.compute(data.M);
  if (data.llt.info() != Eigen::Success) return ModelStatus::kNotPositiveDefinite;
  data.qdd = tau - data.tau - model.viscous.cwiseProduct(qd);
  passes::solveMassInPlace(data, data.qdd);
  return ModelStatus::kOk;
}

}  // namespace passes

ModelStatus forwardDynamics(const RobotModel& model, RobotData& data, const VecQ& q, const VecQ& qd,
                            const VecQ& tau, const Vec3& F) noexcept {
  return passes::solveForwardDynamics(model, data, q, qd, tau, F);
}

Mat3 contactPointInertia(const RobotModel& model, RobotData& data, const VecQ& q) noexcept {
  massMatrix(model, data, q);
  contactJacobian(model, data);
  data.llt.compute(data.M);
  const Jac3 Jp = data.J.topRows<3>();
  MatQ3 MinvJt = Jp.transpose();
  data.llt.solveInPlace(MinvJt);
  const Mat3 inv_lambda = Jp * MinvJt;
  return inv_lambda.inverse();
}

double kineticEnergy(const RobotModel& model, RobotData& data, const VecQ& q,
                     const VecQ& qd) noexcept {
  massMatrix(model, data, q);
  return 0.5 * qd.dot(data.M * qd);
}

}  // namespace planner::model
