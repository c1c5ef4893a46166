#include "planner/reference/path.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "config/contact.hpp"
#include "config/task.hpp"

namespace planner::reference {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// A point of the curve and its first two time derivatives in the plane coordinates (e1, e2).
struct Planar {
  double x, y, vx, vy, ax, ay;
};

Planar planarCurve(PathKind kind, double size, double th, double w) noexcept {
  const double s = std::sin(th);
  const double c = std::cos(th);
  const double w2 = w * w;
  switch (kind) {
    case PathKind::kCircle:
      return {size * c, size * s, -size * w * s, size * w * c, -size * w2 * c, -size * w2 * s};
    case PathKind::kEight: {
      // y = a sin th cos th = (a/2) sin 2th.
      const double s2 = std::sin(2.0 * th);
      const double c2 = std::cos(2.0 * th);
      return {size * s,      0.5 * size * s2, size * w * c,
              size * w * c2, -size * w2 * s,  -2.0 * size * w2 * s2};
    }
    case PathKind::kProbe:
      return {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    case PathKind::kLine:
    case PathKind::kSlide:
    case PathKind::kTable:  // sampled from its spline, never here
      break;
  }
  const double h = 0.5 * size;
  return {-h * c, 0.0, h * w * s, 0.0, h * w2 * c, 0.0};
}

bool finite(const Vec3& v) noexcept { return v.allFinite(); }

}  // namespace

Path Path::fromConfig(PathKind kind) {
  namespace task = config::task;
  double size = task::kLineLength;
  double period = task::kLinePeriod;
  if (kind == PathKind::kSlide) {
    period = config::sysid::kSlidePeriod;
  } else if (kind == PathKind::kProbe) {
    size = 1.0;  // a placeholder for the constructor's check: the probe stands still
    period = config::sysid::kProbeCycles / config::sysid::kProbeFrequency;
  } else if (kind == PathKind::kCircle) {
    size = task::kCircleRadius;
    period = task::kCirclePeriod;
  } else if (kind == PathKind::kEight) {
    size = task::kEightSize;
    period = task::kEightPeriod;
  }
  Path p(kind, model::toEigen(config::contact::kPoint), model::toEigen(config::contact::kNormal),
         model::toEigen(task::kPathAxis), size, period);
  if (kind == PathKind::kProbe) p.size_ = 0.0;
  return p;
}

Path::Path(PathKind kind, const Vec3& centre, const Vec3& surface_normal, const Vec3& axis,
           double size, double period)
    : kind_(kind), c_(centre), size_(size), period_(period) {
  if (!finite(centre) || !finite(surface_normal) || !finite(axis) || !std::isfinite(size) ||
      !std::isfinite(period)) {
    throw std::invalid_argument("Path: non-finite parameter");
  }
  if (!(size > 0.0) || !(period > 0.0)) {
    throw std::invalid_argument("Path: size and period must be positive");
  }
  const double n_norm = surface_normal.norm();
  if (!(n_norm > 0.0)) throw std::invalid_argument("Path: zero surface normal");
  n_ = surface_normal / n_norm;
  const Vec3 in_plane = axis - n_.dot(axis) * n_;
  const double in_plane_norm = in_plane.norm();
  if (!(in_plane_norm > kEps * axis.norm())) {
    throw std::invalid_argument("Path: axis along the surface normal");
  }
  e1_ = in_plane / in_plane_norm;
  e2_ = n_.cross(e1_);
}

Path Path::fromTable(const Vec3& centre, const Vec3& surface_normal, const Vec3& axis,
                     std::shared_ptr<const PeriodicSpline2> curve) {
  if (!curve) throw std::invalid_argument("Path: no table");
  // The plane and its axes as for the analytic paths (size 1: a placeholder, unused).
  Path p(PathKind::kCircle, centre, surface_normal, axis, 1.0, curve->period());
  p.kind_ = PathKind::kTable;
  p.size_ = 0.0;
  p.table_ = std::move(curve);
  return p;
}

PathSample Path::sample(double t) const noexcept {
  Planar q{};
  if (kind_ == PathKind::kTable) {
    const PlanarPoint c = table_->eval(t);
    q = {c.x, c.y, c.vx, c.vy, c.ax, c.ay};
  } else {
    const double w = 2.0 * std::numbers::pi / period_;
    const double tau = t - period_ * std::floor(t / period_);
    q = planarCurve(kind_, size_, w * tau, w);
  }

  PathSample out;
  out.p = c_ + q.x * e1_ + q.y * e2_;
  out.v = q.vx * e1_ + q.vy * e2_;
  out.a = q.ax * e1_ + q.ay * e2_;
  out.speed = std::hypot(q.vx, q.vy);

  // Planar tangent (tx, ty) and the signed curvature numerator (v x a).n in plane coordinates.
  double tx = 1.0;
  double ty = 0.0;
  if (out.speed > 0.0) {
    tx = q.vx / out.speed;
    ty = q.vy / out.speed;
  }
  const double cross = q.vx * q.ay - q.vy * q.ax;
  const double speed3 = out.speed * out.speed * out.speed;
  out.kappa = (!straight() && speed3 > 0.0) ? std::abs(cross) / speed3 : 0.0;
  out.tangent = tx * e1_ + ty * e2_;
  if (straight() || kind_ == PathKind::kProbe) {
    out.normal = e2_;
  } else {
    // n x tangent = (-ty, tx) turns left; the centre of curvature is on the left where the
    // curve turns left ((v x a).n > 0).
    const double side = cross < 0.0 ? -1.0 : 1.0;
    out.normal = side * (-ty * e1_ + tx * e2_);
  }
  return out;
}

}  // namespace planner::reference
