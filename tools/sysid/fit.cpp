#include "tools/sysid/fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "config/tools/sysid.hpp"
#include "planner/model/hertz.hpp"

namespace sysid {

namespace hz = planner::model::hertz;

namespace {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

constexpr double kMadToSigma = 1.4826;  // median absolute deviation of a normal / sigma

bool validModel(double R, double nu) noexcept {
  return std::isfinite(R) && R > 0.0 && std::isfinite(nu) && nu >= 0.0 && nu < 0.5;
}

/// (9 F^2 / (16 R))^(1/3) [N^(2/3) m^(-1/3)], 0 for F <= 0: the Hertz indentation times
/// E*^(2/3), so the inverse law's regressor of E*^(-2/3).
double hertzShape(double F, double R) noexcept {
  return F <= 0.0 ? 0.0 : std::cbrt(9.0 * F * F / (16.0 * R));
}

/// The friction law's regressors of (mu, k_d): F_n times the contact-size factor, and v.
Vec2 frictionRegressors(const SlidingSample& s, double E_star, double R, double nu) noexcept {
  const double a = hz::contactRadius(hz::indentation(s.normal_force, E_star, R), R);
  return {s.normal_force * hz::frictionFactor(a, R, nu), s.speed};
}

/// Huber's weight of a residual |r| at the threshold k (k <= 0: no residual is beyond it).
double huber(double abs_r, double k) noexcept { return abs_r <= k || k <= 0.0 ? 1.0 : k / abs_r; }

/// 1 - SSR / SST (0 when the data has no spread).
double rSquared(double ssr, double sst) noexcept { return sst > 0.0 ? 1.0 - ssr / sst : 0.0; }

/// Half-widths of the 95 % intervals from the covariance s^2 (A^T A)^-1 of a 2-parameter fit.
Vec2 halfWidths(const Mat2& normal, double ssr, int n) noexcept {
  const double s2 = ssr / static_cast<double>(n - 2);
  const Mat2 cov = s2 * normal.inverse();
  return config::sysid::kConfidenceZ * cov.diagonal().cwiseMax(0.0).cwiseSqrt();
}

}  // namespace

bool inContact(const IndentationSample& s) noexcept {
  return s.force >= config::sysid::kContactForce;
}

bool inSlidingContact(const SlidingSample& s) noexcept {
  return s.normal_force >= config::sysid::kContactForce &&
         s.speed >= config::sysid::kMinSlidingSpeed;
}

const char* toString(FitStatus status) noexcept {
  switch (status) {
    case FitStatus::kOk:
      return "ok";
    case FitStatus::kNoContact:
      return "no_contact";
    case FitStatus::kNonFinite:
      return "non_finite";
    case FitStatus::kBadModel:
      return "bad_model";
    case FitStatus::kDiverged:
      return "diverged";
  }
  return "?";
}

HertzFit fitHertzRigidMount(std::span<const IndentationSample> samples, double tip_radius,
                            double nu) noexcept {
  HertzFit fit;
  if (!validModel(tip_radius, nu)) {
    fit.status = FitStatus::kBadModel;
    return fit;
  }
  // F = c E s^(3/2), s = depth + offset; in the unknowns p = (E / E0, offset / R), scaled to
  // order one so that the 2 x 2 normal equations stay well conditioned.
  const double c = 4.0 / 3.0 * std::sqrt(tip_radius) / (1.0 - nu * nu);
  double sum_fg = 0.0, sum_gg = 0.0, sum_f = 0.0;
  for (const IndentationSample& s : samples) {
    if (!std::isfinite(s.depth) || !std::isfinite(s.force)) {
      fit.status = FitStatus::kNonFinite;
      return fit;
    }
    if (!inContact(s) || s.depth <= 0.0) continue;
    const double g = c * s.depth * std::sqrt(s.depth);
    sum_fg += s.force * g;
    sum_gg += g * g;
    sum_f += s.force;
    ++fit.samples;
  }
  if (fit.samples < config::sysid::kMinSamples || sum_gg <= 0.0) {
    fit.status = FitStatus::kNoContact;
    return fit;
  }
  const double E0 = sum_fg / sum_gg;  // the closed form at offset 0
  const double mean_f = sum_f / fit.samples;
  if (!(E0 > 0.0)) {
    fit.status = FitStatus::kNoContact;
    return fit;
  }

  struct Normal {
    Mat2 JtJ = Mat2::Zero();
    Vec2 Jtr = Vec2::Zero();
    double ssr = 0.0, sst = 0.0;
  };
  const auto linearise = [&](const Vec2& p) {
    Normal n;
    const double E = p[0] * E0, offset = p[1] * tip_radius;
    for (const IndentationSample& s : samples) {
      if (!inContact(s) || s.depth <= 0.0) continue;
      const double d = std::max(s.depth + offset, 0.0);
      const double root = std::sqrt(d);
      const double r = s.force - c * E * d * root;
      // d F / d p: E0 c s^(3/2) and R 3/2 c E s^(1/2) (zero where the offset lifts it off).
      const Vec2 J(E0 * c * d * root, tip_radius * 1.5 * c * E * root);
      n.JtJ.noalias() += J * J.transpose();
      n.Jtr.noalias() += J * r;
      n.ssr += r * r;
      n.sst += (s.force - mean_f) * (s.force - mean_f);
    }
    return n;
  };

  Vec2 p(1.0, 0.0);
  Normal n = linearise(p);
  double lambda = 1e-3;  // Levenberg-Marquardt damping, relative to diag(J^T J)
  bool converged = false;
  for (fit.iterations = 0; fit.iterations < config::sysid::kHertzIterations && !converged;
       ++fit.iterations) {
    Mat2 A = n.JtJ;
    A.diagonal() *= 1.0 + lambda;
    const Vec2 step = A.ldlt().solve(n.Jtr);
    if (!step.allFinite()) {
      fit.status = FitStatus::kNonFinite;
      return fit;
    }
    const Vec2 trial = p + step;
    const Normal m = linearise(trial);
    if (m.ssr <= n.ssr) {
      converged = step.norm() <= config::sysid::kHertzTolerance * (1.0 + p.norm()) ||
                  n.ssr - m.ssr <= config::sysid::kHertzTolerance * n.ssr;
      p = trial;
      n = m;
      lambda = std::max(lambda * 0.1, 1e-12);
    } else {
      lambda *= 10.0;
      converged = lambda > 1e12;  // no descent left: at the minimum to rounding
    }
  }
  if (!converged) {
    fit.status = FitStatus::kDiverged;
    return fit;
  }
  const Vec2 half = halfWidths(n.JtJ, n.ssr, fit.samples);
  fit.young_modulus = {p[0] * E0, half[0] * E0};
  fit.offset = {p[1] * tip_radius, half[1] * tip_radius};
  fit.r_squared = rSquared(n.ssr, n.sst);
  fit.rms = std::sqrt(n.ssr / fit.samples);
  fit.status = fit.young_modulus.value > 0.0 ? FitStatus::kOk : FitStatus::kDiverged;
  return fit;
}

HertzFit fitHertz(std::span<const IndentationSample> samples, double tip_radius,
                  double nu) noexcept {
  HertzFit fit;
  if (!validModel(tip_radius, nu)) {
    fit.status = FitStatus::kBadModel;
    return fit;
  }
  // depth = -offset + u h(F) + c F with h(F) = (9 F^2 / (16 R))^(1/3), u = E*^(-2/3): the
  // normal equations of the three regressors (1, h / h_s, F / F_s), scaled to order one.
  using Vec3d = Eigen::Vector3d;
  using Mat3d = Eigen::Matrix3d;
  constexpr double kForceScale = 1.0;  // [N]
  const double h_scale = hertzShape(kForceScale, tip_radius);
  Mat3d XtX = Mat3d::Zero();
  Vec3d Xty = Vec3d::Zero();
  double sum_y = 0.0, sum_yy = 0.0;
  for (const IndentationSample& s : samples) {
    if (!std::isfinite(s.depth) || !std::isfinite(s.force)) {
      fit.status = FitStatus::kNonFinite;
      return fit;
    }
    if (!inContact(s)) continue;
    const Vec3d x(1.0, hertzShape(s.force, tip_radius) / h_scale, s.force / kForceScale);
    XtX.noalias() += x * x.transpose();
    Xty.noalias() += x * s.depth;
    sum_y += s.depth;
    sum_yy += s.depth * s.depth;
    ++fit.samples;
  }
  if (fit.samples < config::sysid::kMinSamples) {
    fit.status = FitStatus::kNoContact;
    return fit;
  }
  const Eigen::ColPivHouseholderQR<Mat3d> qr(XtX);
  if (qr.rank() < 3) {
    fit.status = FitStatus::kNoContact;  // the forces do not vary: nothing to tell E apart
    return fit;
  }
  const Vec3d beta = qr.solve(Xty);
  if (!beta.allFinite()) {
    fit.status = FitStatus::kNonFinite;
    return fit;
  }
  // SSR = y'y - 2 b'X'y + b'X'X b; SST about the mean.
  const double n = fit.samples;
  const double ssr = std::max(sum_yy - 2.0 * beta.dot(Xty) + beta.dot(XtX * beta), 0.0);
  const double sst = sum_yy - sum_y * sum_y / n;
  const Mat3d cov = ssr / (n - 3.0) * XtX.inverse();
  const Vec3d half = config::sysid::kConfidenceZ * cov.diagonal().cwiseMax(0.0).cwiseSqrt();
  const double u = beta[1] / h_scale;  // E*^(-2/3)
  if (!(u > 0.0)) {
    fit.status = FitStatus::kDiverged;  // the depth does not grow with the force
    return fit;
  }
  // E = (1 - nu^2) u^(-3/2); its interval by the delta method, |dE/du| = 3/2 E / u.
  const double E = (1.0 - nu * nu) * std::pow(u, -1.5);
  fit.young_modulus = {E, 1.5 * E / u * half[1] / h_scale};
  fit.offset = {-beta[0], half[0]};
  fit.compliance = {beta[2] / kForceScale, half[2] / kForceScale};
  fit.r_squared = rSquared(ssr, sst);
  fit.rms = std::sqrt(ssr / n);
  fit.iterations = 1;
  fit.status = FitStatus::kOk;
  return fit;
}

double hertzDepth(const HertzFit& fit, double force, double tip_radius, double nu) noexcept {
  const double E_star = hz::effectiveModulus(fit.young_modulus.value, nu);
  return hertzShape(force, tip_radius) * std::pow(E_star, -2.0 / 3.0) +
         fit.compliance.value * force - fit.offset.value;
}

FrictionFit fitFriction(std::span<const SlidingSample> samples, double tip_radius, double nu,
                        double young_modulus) {
  FrictionFit fit;
  if (!validModel(tip_radius, nu) || !std::isfinite(young_modulus) || young_modulus <= 0.0) {
    fit.status = FitStatus::kBadModel;
    return fit;
  }
  const double E_star = hz::effectiveModulus(young_modulus, nu);
  // The regressors (F_n times the contact-size factor of mu, and v) of the samples used.
  std::vector<Vec2> x;
  std::vector<double> y;
  x.reserve(samples.size());
  y.reserve(samples.size());
  for (const SlidingSample& s : samples) {
    if (!std::isfinite(s.normal_force) || !std::isfinite(s.speed) || !std::isfinite(s.friction)) {
      fit.status = FitStatus::kNonFinite;
      return fit;
    }
    if (!inSlidingContact(s)) continue;
    x.push_back(frictionRegressors(s, E_star, tip_radius, nu));
    y.push_back(s.friction);
  }
  fit.samples = static_cast<int>(y.size());
  if (fit.samples < config::sysid::kMinSamples) {
    fit.status = FitStatus::kNoContact;
    return fit;
  }

  std::vector<double> w(y.size(), 1.0), abs_r(y.size());
  Vec2 theta = Vec2::Zero();
  Mat2 XtWX = Mat2::Zero();
  bool converged = false;
  for (fit.iterations = 1; fit.iterations <= config::sysid::kIrlsIterations; ++fit.iterations) {
    XtWX.setZero();
    Vec2 XtWy = Vec2::Zero();
    for (std::size_t i = 0; i < y.size(); ++i) {
      XtWX.noalias() += w[i] * x[i] * x[i].transpose();
      XtWy.noalias() += w[i] * x[i] * y[i];
    }
    const Vec2 next = XtWX.ldlt().solve(XtWy);
    if (!next.allFinite()) {
      fit.status = FitStatus::kNonFinite;
      return fit;
    }
    const double change = (next - theta).norm();
    theta = next;
    // Huber's weights at k robust sigmas, the scale from the median absolute residual.
    for (std::size_t i = 0; i < y.size(); ++i) abs_r[i] = std::abs(y[i] - x[i].dot(theta));
    std::vector<double> sorted = abs_r;
    const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
    std::nth_element(sorted.begin(), mid, sorted.end());
    fit.scale = kMadToSigma * *mid;
    const double k = config::sysid::kHuberK * fit.scale;
    fit.downweighted = 0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      w[i] = huber(abs_r[i], k);
      fit.downweighted += w[i] < 1.0;
    }
    if (change <= config::sysid::kIrlsTolerance * (1.0 + theta.norm())) {
      converged = true;
      break;
    }
  }
  if (!converged) {
    fit.status = FitStatus::kDiverged;
    return fit;
  }
  double ssr = 0.0, wssr = 0.0, sst = 0.0, mean = 0.0;
  for (const double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double r = y[i] - x[i].dot(theta);
    ssr += r * r;
    wssr += w[i] * r * r;
    sst += (y[i] - mean) * (y[i] - mean);
  }
  // Intervals of the final weighted least-squares problem (weights held fixed).
  const Vec2 half = halfWidths(XtWX, wssr, fit.samples);
  fit.mu = {theta[0], half[0]};
  fit.k_d = {theta[1], half[1]};
  fit.r_squared = rSquared(ssr, sst);
  fit.rms = std::sqrt(ssr / static_cast<double>(y.size()));
  fit.status = FitStatus::kOk;
  return fit;
}

double frictionForce(const FrictionFit& fit, const SlidingSample& s, double tip_radius, double nu,
                     double young_modulus) noexcept {
  const double E_star = hz::effectiveModulus(young_modulus, nu);
  return frictionRegressors(s, E_star, tip_radius, nu).dot(Vec2(fit.mu.value, fit.k_d.value));
}

double huberWeight(const FrictionFit& fit, const SlidingSample& s, double tip_radius, double nu,
                   double young_modulus) noexcept {
  if (!inSlidingContact(s)) return 0.0;
  const double r = s.friction - frictionForce(fit, s, tip_radius, nu, young_modulus);
  return huber(std::abs(r), config::sysid::kHuberK * fit.scale);
}

}  // namespace sysid
