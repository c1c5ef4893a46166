#pragma once
// Validity of configuration values, as constexpr predicates: the config headers static_assert
// each group with them, so that an invalid value fails to compile (tests/config mutate the real
// headers to prove it).

#include <array>
#include <cstddef>

#include "config/types.hpp"

namespace config {

constexpr double norm2(Vec3 v) { return v.x * v.x + v.y * v.y + v.z * v.z; }
constexpr double norm2(Quat q) { return q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z; }
constexpr bool unitLength(Vec3 v) { return norm2(v) > 1.0 - 1e-9 && norm2(v) < 1.0 + 1e-9; }

constexpr Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/// Two directions that span a plane (|a x b| well above round-off of |a| |b|).
constexpr bool notParallel(Vec3 a, Vec3 b) {
  constexpr double kEps = 1e-12;
  return norm2(cross(a, b)) > kEps * kEps * norm2(a) * norm2(b);
}

/// Triangle inequality of a physical inertia: each principal moment <= sum of the other two.
constexpr bool physicalInertia(Vec3 i) {
  return i.x > 0 && i.y > 0 && i.z > 0 && i.x <= i.y + i.z && i.y <= i.x + i.z && i.z <= i.x + i.y;
}

/// Positive masses, physical inertias, non-degenerate rotations, ordered limits.
template <std::size_t N>
constexpr bool validChain(const std::array<LinkSpec, N>& links) {
  for (const LinkSpec& l : links) {
    if (!(l.mass > 0) || !physicalInertia(l.inertia_diag)) return false;
    if (!(norm2(l.quat) > 0) || !(norm2(l.inertia_quat) > 0)) return false;
    if (!(l.q_min < l.q_max) || !(l.qd_max > 0) || !(l.tau_max > 0) || !(l.viscous >= 0)) {
      return false;
    }
  }
  return true;
}

/// A rigid tool: non-negative mass, physical inertia (if it has mass), a real tip sphere.
constexpr bool validTool(const ToolSpec& t) {
  return t.mass >= 0 && (t.mass == 0 || physicalInertia(t.inertia_diag)) && t.tip_radius > 0;
}

/// Soft surface: E > 0, 0 <= nu < 0.5, mu >= 0, k_d >= 0, unit normal, positive smoothing.
constexpr bool validContact(double E, double nu, double mu, double k_d, Vec3 normal, double eps_v,
                            double eps_F) {
  return E > 0 && nu >= 0 && nu < 0.5 && mu >= 0 && k_d >= 0 && unitLength(normal) && eps_v > 0 &&
         eps_F > 0;
}

template <std::size_t N>
constexpr bool allNonNegative(const std::array<double, N>& values) {
  for (double v : values) {
    if (!(v >= 0)) return false;
  }
  return true;
}

/// Planner grid: positive step and knot count.
constexpr bool validHorizon(double dt, int knots) { return dt > 0 && knots > 0; }

}  // namespace config
