#pragma once
// Reference paths of the paper's tasks on the surface plane: a circle, a figure-eight (lemniscate
// of Gerono) and a straight line there and back, each periodic, with analytic velocity,
// acceleration, unit tangent, in-plane normal and curvature of the reference contact point.
//
// Geometry: the plane through the centre c with unit normal n; in-plane axes e1 = the axis
// projected onto the plane and normalised, e2 = n x e1 (so the circle runs counter-clockwise
// seen from the side n points to). th = 2 pi t / T with t reduced modulo the period T.
//   circle: p = c + r (cos th e1 + sin th e2)           constant speed 2 pi r / T from t = 0
//   eight:  p = c + a (sin th e1 + sin th cos th e2)    starts at the crossing, speed never 0
//   line:   p = c - (L/2) cos th e1                      c - L/2 e1 -> c + L/2 e1 -> back, at rest
//                                                        at both ends, kappa = 0
// The circle and the eight do not start at rest: blending in from rest is the supervisor's job.
//   table:  p = c + x(t) e1 + y(t) e2                   the customer's timed points (a CSV), a
//                                                        periodic cubic spline (periodic_spline)
// And the identification tasks (config::sysid):
//   probe:  p = c                                       at rest (tangent e1, normal e2)
//   slide:  the line, of its own length and period

#include <cstdint>
#include <memory>

#include "planner/model/types.hpp"
#include "planner/reference/periodic_spline.hpp"

namespace planner::reference {

using model::Vec3;

enum class PathKind : std::uint8_t { kCircle, kEight, kLine, kTable, kProbe, kSlide };

/// The task's name on the command lines and in the summaries.
[[nodiscard]] constexpr const char* toString(PathKind kind) noexcept {
  switch (kind) {
    case PathKind::kCircle:
      return "circle";
    case PathKind::kEight:
      return "eight";
    case PathKind::kLine:
      return "line";
    case PathKind::kTable:
      return "table";
    case PathKind::kProbe:
      return "probe";
    case PathKind::kSlide:
      return "slide";
  }
  return "unknown";
}

/// The reference contact point at one time, world frame.
struct PathSample {
  Vec3 p;        ///< [m] position
  Vec3 v;        ///< [m/s] velocity
  Vec3 a;        ///< [m/s^2] acceleration
  Vec3 tangent;  ///< unit, along v (for v = 0: +e1, the line's ends)
  /// Unit, in the surface plane, perpendicular to the tangent, towards the centre of curvature.
  /// Where the curvature vanishes: n x tangent (the eight's crossing, where the normal flips
  /// side); on the line the constant e2.
  Vec3 normal;
  double speed = 0.0;  ///< [m/s] |v|
  double kappa = 0.0;  ///< [1/m] curvature |v x a| / |v|^3 >= 0 (0 where v = 0)
};

/// A periodic reference path on a plane (constant parameters; sampling is pure).
class Path {
 public:
  /// The configured task path: centre config::contact::kPoint, normal config::contact::kNormal,
  /// axis config::task::kPathAxis, size and period from config::task (probe and slide:
  /// config::sysid; the probe's period is its whole duration, kProbeCycles / kProbeFrequency).
  static Path fromConfig(PathKind kind);

  /// size: [m] radius of the circle, half-width a of the eight, full length L of the line.
  /// period: [s] one lap / figure / there and back. surface_normal need not be unit; axis is
  /// projected onto the plane. Throws std::invalid_argument for non-finite values, size or
  /// period <= 0, a zero normal or an axis along the normal.
  Path(PathKind kind, const Vec3& centre, const Vec3& surface_normal, const Vec3& axis, double size,
       double period);

  /// A table path: the closed curve `curve` (plane coordinates along e1, e2 from the centre) on
  /// the plane through `centre` with normal `surface_normal`, e1 from `axis` as above; its
  /// period is the curve's. Throws std::invalid_argument as the constructor above.
  static Path fromTable(const Vec3& centre, const Vec3& surface_normal, const Vec3& axis,
                        std::shared_ptr<const PeriodicSpline2> curve);

  /// The path at time t [s] (any finite t; periodic in t with period()).
  [[nodiscard]] PathSample sample(double t) const noexcept;

  [[nodiscard]] PathKind kind() const noexcept { return kind_; }
  [[nodiscard]] const Vec3& centre() const noexcept { return c_; }
  [[nodiscard]] const Vec3& surfaceNormal() const noexcept { return n_; }  ///< unit
  [[nodiscard]] const Vec3& e1() const noexcept { return e1_; }
  [[nodiscard]] const Vec3& e2() const noexcept { return e2_; }
  [[nodiscard]] double size() const noexcept { return size_; }  ///< [m] (table, probe: 0)
  /// The line and the slide: straight, curvature 0, in-plane normal e2.
  [[nodiscard]] bool straight() const noexcept {
    return kind_ == PathKind::kLine || kind_ == PathKind::kSlide;
  }
  [[nodiscard]] double period() const noexcept { return period_; }  ///< [s]

 private:
  PathKind kind_;
  Vec3 c_, n_, e1_, e2_;
  double size_, period_;
  std::shared_ptr<const PeriodicSpline2> table_;  // kTable only (shared: a Path is a value)
};

}  // namespace planner::reference
