#include "planner/ocp/projection.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "config/solver.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/kinematics.hpp"

namespace planner::ocp {
namespace {

constexpr int kNewtonCap = config::projection::kConeNewtonIterations;
constexpr double kRelativeTol = config::projection::kConeTolerance;

}  // namespace

Bounds Bounds::fromRobot(const model::RobotModel& robot) noexcept {
  return {robot.q_min,
          robot.q_max,
          robot.qd_max,
          robot.tau_max,
          config::cost::kNormalForceMin,
          config::cost::kNormalForceMax};
}

VecQ projectPositions(const Bounds& b, const VecQ& q) noexcept {
  return q.cwiseMax(b.q_min).cwiseMin(b.q_max);
}

VecQ projectVelocities(const Bounds& b, const VecQ& qd) noexcept {
  return qd.cwiseMax(-b.qd_max).cwiseMin(b.qd_max);
}

VecU projectTorques(const Bounds& b, const VecU& u) noexcept {
  return u.cwiseMax(-b.tau_max).cwiseMin(b.tau_max);
}

Vec3 projectForce(const Bounds& b, const Vec3& n, const Vec3& F) noexcept {
  const double F_n = n.dot(F);
  const double clamped = std::min(std::max(F_n, b.F_n_min), b.F_n_max);
  return F + (clamped - F_n) * n;
}

model::ModelStatus ContactCone::at(const model::CoupledModel& model, model::CoupledData& data,
                                   const VecQ& q, const Vec3& path_normal, double kappa,
                                   ContactCone& out) noexcept {
  if (!(q.allFinite() && path_normal.allFinite() && std::isfinite(kappa) && kappa >= 0)) {
    return model::ModelStatus::kNonFinite;
  }
  // m_eff = 1 / (e^T J_p M^-1 J_p^T e) (contact_constraint.hpp) without its gradient: one
  // CRBA, one Cholesky and one solve.
  model::RobotData& rd = data.robot;
  model::massMatrix(model.robot, rd, q);
  const model::Jac3 Jp = model::contactJacobian(model.robot, rd).topRows<3>();
  rd.llt.compute(rd.M);
  if (rd.llt.info() != Eigen::Success) return model::ModelStatus::kNotPositiveDefinite;
  VecQ w = Jp.transpose() * path_normal;
  rd.llt.solveInPlace(w);
  const double inv_m = path_normal.dot(Jp * w);
  if (!(inv_m > 0)) return model::ModelStatus::kNotPositiveDefinite;
  const Vec3& n = model.contact.n;
  out.B.noalias() = std::sqrt(kappa / inv_m) * (model::Mat3::Identity() - n * n.transpose()) * Jp;
  out.n = n;
  out.mu = model.contact.mu;
  return model::ModelStatus::kOk;
}

double ContactCone::value(const VecQ& qd, const Vec3& F) const noexcept {
  return (B * qd).squaredNorm() - mu * n.dot(F);
}

ProjectionStatus projectContact(const ContactCone& cone, VecQ& qd, Vec3& F) noexcept {
  if (!(qd.allFinite() && F.allFinite() && cone.B.allFinite() && std::isfinite(cone.mu))) {
    return ProjectionStatus::kNonFinite;
  }
  if (cone.value(qd, F) <= 0) return ProjectionStatus::kOk;
  const model::Mat3 BBt = cone.B * cone.B.transpose();
  const Eigen::SelfAdjointEigenSolver<model::Mat3> eig(BBt);
  const Vec3 m = eig.eigenvalues().cwiseMax(0.0);
  const Vec3 b0 = cone.B * qd;
  const Vec3 beta = eig.eigenvectors().transpose() * b0;
  const double mu = cone.mu;
  const double F_n0 = cone.n.dot(F);
  const double scale = b0.squaredNorm() + std::abs(mu * F_n0) + 1.0;
  // phi is convex and decreasing, and phi(0) > 0: Newton from 0 increases monotonically to the
  // root without overshooting.
  double lambda = 0;
  bool converged = false;
  for (int it = 0; it < kNewtonCap; ++it) {
    double phi = -mu * (F_n0 + lambda * mu);
    double dphi = -mu * mu;
    for (int i = 0; i < 3; ++i) {
      const double d = 1.0 + 2.0 * lambda * m[i];
      phi += beta[i] * beta[i] / (d * d);
      dphi -= 4.0 * m[i] * beta[i] * beta[i] / (d * d * d);
    }
    if (std::abs(phi) <= kRelativeTol * scale || !(dphi < 0)) {
      converged = std::abs(phi) <= kRelativeTol * scale;
      break;
    }
    lambda -= phi / dphi;
  }
  if (!converged) return ProjectionStatus::kNotConverged;
  // B qd = (I + 2 lambda B B^T)^-1 B qd0, then qd = qd0 - 2 lambda B^T (B qd).
  const Vec3 inv = (1.0 + 2.0 * lambda * m.array()).inverse().matrix();
  const Vec3 Bqd = eig.eigenvectors() * (inv.cwiseProduct(beta));
  qd -= 2.0 * lambda * cone.B.transpose() * Bqd;
  F += lambda * mu * cone.n;
  return ProjectionStatus::kOk;
}

}  // namespace planner::ocp
