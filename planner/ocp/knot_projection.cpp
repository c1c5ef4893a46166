#include "planner/ocp/knot_projection.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace planner::ocp {
namespace {

using model::kNq;
using MatQ = Eigen::Matrix<double, kNq, kNq>;
using Mask = Eigen::Array<bool, kNq, 1>;

/// min 1/2 x^T H x - a^T x over lo <= x <= hi (H positive definite, lo <= 0 <= hi): a primal
/// active-set method, which terminates finitely; 7 variables, so a few fixed-size solves.
/// Also returns the free set (for the derivative of the solution in the outer search).
bool boxQp(const MatQ& H, const VecQ& a, const VecQ& lo, const VecQ& hi, VecQ& x, Mask& fixed) {
  x = a.cwiseMax(lo).cwiseMin(hi);
  fixed = (x.array() != a.array());
  Eigen::LLT<MatQ> llt;
  for (int it = 0; it < config::projection::kBoxQpIterations; ++it) {
    // Minimiser with the fixed set held: rows of fixed variables replaced by identity.
    MatQ K = H;
    VecQ rhs = a;
    for (int i = 0; i < kNq; ++i) {
      if (!fixed[i]) continue;
      rhs -= H.col(i) * x[i];
    }
    for (int i = 0; i < kNq; ++i) {
      if (!fixed[i]) continue;
      K.row(i).setZero();
      K.col(i).setZero();
      K(i, i) = 1.0;
      rhs[i] = x[i];
    }
    llt.compute(K);
    if (llt.info() != Eigen::Success) return false;
    const VecQ target = llt.solve(rhs);
    const VecQ p = target - x;
    if (p.lpNorm<Eigen::Infinity>() <= 1e-15 * (1.0 + x.lpNorm<Eigen::Infinity>())) {
      // Stationary on the working set: release the fixed variable with the wrong-signed
      // multiplier (gradient pointing into the box), or stop at the optimum.
      const VecQ grad = H * x - a;
      int worst = -1;
      double worst_value = 0;
      for (int i = 0; i < kNq; ++i) {
        if (!fixed[i]) continue;
        const double wrong = x[i] <= lo[i] ? -grad[i] : grad[i];  // > 0: wants to move inside
        if (wrong > worst_value) {
          worst_value = wrong;
          worst = i;
        }
      }
      if (worst < 0) return true;
      fixed[worst] = false;
      continue;
    }
    // Longest feasible step along p; the blocking bound joins the fixed set.
    double alpha = 1.0;
    int blocking = -1;
    for (int i = 0; i < kNq; ++i) {
      if (fixed[i] || p[i] == 0) continue;
      const double room = (p[i] > 0 ? hi[i] : lo[i]) - x[i];
      const double step = room / p[i];
      if (step < alpha) {
        alpha = step;
        blocking = i;
      }
    }
    x += alpha * p;
    if (blocking >= 0) {
      x[blocking] = p[blocking] > 0 ? hi[blocking] : lo[blocking];
      fixed[blocking] = true;
    }
  }
  return false;
}

}  // namespace

ProjectionStatus projectLambda(const Bounds& b, const ContactCone& cone, VecL& lambda,
                               int& iterations) noexcept {
  iterations = 0;
  if (!lambda.allFinite() || !cone.B.allFinite() || !std::isfinite(cone.mu)) {
    return ProjectionStatus::kNonFinite;
  }
  const Vec3& n = cone.n;
  const VecQ a = lambda.head<kNq>();
  const Vec3 F0 = lambda.tail<model::kNf>();
  const double f0 = n.dot(F0);
  const double mu = cone.mu;
  auto band = [&](double f) { return std::min(std::max(f, b.F_n_min), b.F_n_max); };
  // The box projection inside the cone is the answer (nearest in a superset).
  VecQ qd = projectVelocities(b, a);
  double f = band(f0);
  if (cone.value(qd, f * n) <= 0) {
    lambda.head<kNq>() = qd;
    lambda.tail<model::kNf>() = F0 + (f - f0) * n;
    return ProjectionStatus::kOk;
  }
  // KKT with the cone multiplier l >= 0: qd(l) = argmin_box 1/2|qd - a|^2 + l |B qd|^2 and
  // f(l) = band(f0 + l mu) (the tangential force is free). g(l) = |B qd(l)|^2 - mu f(l) is
  // continuous and non-increasing (the derivative of the concave dual); its root is the
  // projection. Safeguarded Newton on g inside a bracket [lo, hi] with g(lo) > 0 >= g(hi).
  const MatQ BtB = cone.B.transpose() * cone.B;
  Mask fixed;
  auto evaluate = [&](double l, double& g, double& dg) {
    const MatQ H = MatQ::Identity() + 2.0 * l * BtB;
    if (!boxQp(H, a, -b.qd_max, b.qd_max, qd, fixed)) return false;
    const double fl = f0 + l * mu;
    f = band(fl);
    const VecQ BtBqd = BtB * qd;
    g = qd.dot(BtBqd) - mu * f;
    // dqd/dl on the free set: -H_FF^-1 (2 B^T B qd)_F.
    MatQ K = H;
    VecQ rhs = -2.0 * BtBqd;
    for (int i = 0; i < kNq; ++i) {
      if (!fixed[i]) continue;
      K.row(i).setZero();
      K.col(i).setZero();
      K(i, i) = 1.0;
      rhs[i] = 0;
    }
    const VecQ dqd = K.llt().solve(rhs);
    const bool banded = fl > b.F_n_min && fl < b.F_n_max;
    dg = 2.0 * BtBqd.dot(dqd) - (banded ? mu * mu : 0.0);
    return std::isfinite(g);
  };
  const double scale = 1.0 + (cone.B * a).squaredNorm() + std::abs(mu * f0);
  const double tol = config::projection::kConeTolerance * scale;
  double lo = 0, hi = 1.0, g = 0, dg = 0;
  for (;; hi *= 4.0) {  // the bracket: g(hi) <= 0 (|B qd| -> 0 and f -> F_n_max as l grows)
    if (!evaluate(hi, g, dg)) return ProjectionStatus::kNotConverged;
    if (g <= 0) break;
    lo = hi;
    if (hi > 1e30) return ProjectionStatus::kNotConverged;
  }
  double l = hi;
  for (iterations = 1; iterations <= config::projection::kConeNewtonIterations; ++iterations) {
    if (std::abs(g) <= tol) break;
    double next = dg < 0 ? l - g / dg : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    l = next;
    if (!evaluate(l, g, dg)) return ProjectionStatus::kNotConverged;
    if (g > 0) {
      lo = l;
    } else {
      hi = l;
    }
    if (hi - lo <= 1e-15 * hi) break;
  }
  // At the root to rounding (|g| <= tol: the cone holds to 1e-14 of the point's scale), or
  // the bracket collapsed onto it.
  if (!(std::abs(g) <= tol) && hi - lo > 1e-15 * hi) return ProjectionStatus::kNotConverged;
  lambda.head<kNq>() = qd;
  lambda.tail<model::kNf>() = F0 + (f - f0) * n;
  return ProjectionStatus::kOk;
}

}  // namespace planner::ocp
