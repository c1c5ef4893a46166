#pragma once
// A closed planar curve through timed points, as a periodic cubic spline (C2: continuous
// velocity and acceleration, which the contact constraint's curvature needs), for the
// customer's own task paths (a CSV of t, x, y). Built once at set-up (heap there); evaluation
// is pure, allocation-free, O(log n).
//
// The points (t_i, x_i, y_i), i = 0..n, with t_0 = 0 < t_1 < ... < t_n = T the period and the
// last point equal to the first (the path closes); each coordinate gets the periodic spline
// with second derivatives M_i from the cyclic tridiagonal system
//   h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1}),
//   h_i = t_{i+1} - t_i, d_i = (y_{i+1} - y_i) / h_i,  indices mod n,
// solved by the Thomas algorithm with the Sherman-Morrison correction for the corners.

#include <cstddef>
#include <vector>

namespace planner::reference {

/// A point of the curve and its first two time derivatives in plane coordinates.
struct PlanarPoint {
  double x = 0, y = 0, vx = 0, vy = 0, ax = 0, ay = 0;
};

class PeriodicSpline2 {
 public:
  /// t [s] strictly increasing from 0, x, y [m]; the same length n + 1 >= 4, the last point
  /// within `closure` [m] of the first (it is then set equal). Throws std::invalid_argument
  /// naming what is wrong.
  PeriodicSpline2(std::vector<double> t, std::vector<double> x, std::vector<double> y,
                  double closure);

  /// The curve at time t [s] (any finite t; periodic with period()).
  [[nodiscard]] PlanarPoint eval(double t) const noexcept;
  [[nodiscard]] double period() const noexcept { return t_.back(); }
  [[nodiscard]] std::size_t points() const noexcept { return t_.size(); }

 private:
  std::vector<double> t_, x_, y_, mx_, my_;  // knots, values, second derivatives (n + 1 each)
};

}  // namespace planner::reference
