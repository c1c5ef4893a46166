#include "planner/reference/periodic_spline.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace planner::reference {

namespace {

using Eigen::VectorXd;

// GCC 12 reports a "potential null pointer dereference" on the first element of every freshly
// sized vector here once the solver is inlined (it cannot see that n >= 3 is checked before):
// a false positive of this set-up code, silenced for this block alone.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"

/// Solves the cyclic tridiagonal system a_i u_{i-1} + b_i u_i + c_i u_{i+1} = r_i (indices mod
/// n, n >= 3) by Sherman-Morrison over the Thomas algorithm. Set-up only (Eigen's heap).
VectorXd solveCyclic(const VectorXd& a, VectorXd b, const VectorXd& c, const VectorXd& r) {
  const Eigen::Index n = b.size();
  const double gamma = -b(0);
  b(0) -= gamma;
  b(n - 1) -= a(0) * c(n - 1) / gamma;
  const auto thomas = [&](VectorXd rhs) {
    VectorXd cp(n), x(n);
    cp(0) = c(0) / b(0);
    rhs(0) /= b(0);
    for (Eigen::Index i = 1; i < n; ++i) {
      const double m = b(i) - a(i) * cp(i - 1);
      cp(i) = c(i) / m;
      rhs(i) = (rhs(i) - a(i) * rhs(i - 1)) / m;
    }
    x(n - 1) = rhs(n - 1);
    for (Eigen::Index i = n - 1; i-- > 0;) x(i) = rhs(i) - cp(i) * x(i + 1);
    return x;
  };
  const VectorXd x = thomas(r);
  VectorXd u = VectorXd::Zero(n);
  u(0) = gamma;
  u(n - 1) = c(n - 1);
  const VectorXd z = thomas(u);
  const double factor = (x(0) + a(0) * x(n - 1) / gamma) / (1.0 + z(0) + a(0) * z(n - 1) / gamma);
  return x - factor * z;
}

/// Second derivatives at the knots of the periodic spline through (t, y) (y.back() == y[0]).
std::vector<double> secondDerivatives(const std::vector<double>& t, const std::vector<double>& y) {
  const std::size_t n = t.size() - 1;  // distinct knots, >= 3
  const auto size = static_cast<Eigen::Index>(n);
  VectorXd a(size), b(size), c(size), r(size);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t prev = (i + n - 1) % n;
    const double h_prev = t[prev + 1] - t[prev];
    const double h = t[i + 1] - t[i];
    const double d_prev = (y[prev + 1] - y[prev]) / h_prev;
    const double d = (y[i + 1] - y[i]) / h;
    const auto k = static_cast<Eigen::Index>(i);
    a(k) = h_prev;
    b(k) = 2.0 * (h_prev + h);
    c(k) = h;
    r(k) = 6.0 * (d - d_prev);
  }
  const VectorXd m = solveCyclic(a, b, c, r);
  std::vector<double> out(m.data(), m.data() + m.size());
  out.push_back(out.front());
  return out;
}

#pragma GCC diagnostic pop

}  // namespace

PeriodicSpline2::PeriodicSpline2(std::vector<double> t, std::vector<double> x,
                                 std::vector<double> y, double closure)
    : t_(std::move(t)), x_(std::move(x)), y_(std::move(y)) {
  if (t_.size() != x_.size() || t_.size() != y_.size()) {
    throw std::invalid_argument("path table: t, x and y differ in length");
  }
  if (t_.size() < 4) throw std::invalid_argument("path table: at least 4 points (3 + closing)");
  for (std::size_t i = 0; i < t_.size(); ++i) {
    if (!std::isfinite(t_[i]) || !std::isfinite(x_[i]) || !std::isfinite(y_[i])) {
      throw std::invalid_argument("path table: non-finite value in row " + std::to_string(i + 1));
    }
  }
  if (t_[0] != 0.0) throw std::invalid_argument("path table: the first time must be 0");
  for (std::size_t i = 1; i < t_.size(); ++i) {
    if (!(t_[i] > t_[i - 1])) {
      throw std::invalid_argument("path table: times must increase (row " + std::to_string(i + 1) +
                                  ")");
    }
  }
  if (std::hypot(x_.back() - x_[0], y_.back() - y_[0]) > closure) {
    throw std::invalid_argument(
        "path table: the path must close (its last point on its first: it runs periodically)");
  }
  x_.back() = x_[0];
  y_.back() = y_[0];
  mx_ = secondDerivatives(t_, x_);
  my_ = secondDerivatives(t_, y_);
}

PlanarPoint PeriodicSpline2::eval(double t) const noexcept {
  const double period = t_.back();
  const double tau = t - period * std::floor(t / period);
  // The segment [t_i, t_i+1) holding tau.
  const auto it = std::upper_bound(t_.begin(), t_.end(), tau);
  std::size_t i = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
  i = std::min(i, t_.size() - 2);
  const double h = t_[i + 1] - t_[i];
  const double s = tau - t_[i];
  const double u = h - s;
  const auto coordinate = [&](const std::vector<double>& y, const std::vector<double>& m, double& p,
                              double& v, double& a) {
    const double lo = y[i] / h - m[i] * h / 6.0;
    const double hi = y[i + 1] / h - m[i + 1] * h / 6.0;
    p = m[i] * u * u * u / (6.0 * h) + m[i + 1] * s * s * s / (6.0 * h) + lo * u + hi * s;
    v = -m[i] * u * u / (2.0 * h) + m[i + 1] * s * s / (2.0 * h) - lo + hi;
    a = m[i] * u / h + m[i + 1] * s / h;
  };
  PlanarPoint q;
  coordinate(x_, mx_, q.x, q.vx, q.ax);
  coordinate(y_, my_, q.y, q.vy, q.ay);
  return q;
}

}  // namespace planner::reference
