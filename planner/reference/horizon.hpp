#pragma once
// The reference over the planner's horizon: path and desired force at the knots t0 + k dt.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "config/planner.hpp"
#include "planner/reference/force_profile.hpp"
#include "planner/reference/path.hpp"

namespace planner::reference {

/// Status of a reference evaluation (not an error code: on anything but kOk the output is left
/// unchanged).
enum class ReferenceStatus : std::uint8_t {
  kOk,
  kNonFinite  ///< t0 or dt non-finite, dt <= 0, or the last knot time overflowed
};

/// The reference at one knot.
struct ReferenceKnot {
  PathSample path;
  double F_d = 0.0;  ///< [N] desired normal force
};

/// Knots 0..N of a horizon of N intervals.
template <int N>
using ReferenceHorizon = std::array<ReferenceKnot, N + 1>;

/// The horizon of the configured planner grid (N = config::horizon::kKnots).
using ConfigReferenceHorizon = ReferenceHorizon<config::horizon::kKnots>;

/// Fills out[k] with the path and desired force at t0 + k dt [s], k = 0..N (K = N + 1 knots,
/// deduced from out, a ReferenceHorizon<N>).
template <std::size_t K>
[[nodiscard]] ReferenceStatus sampleHorizon(const Path& path, const ForceProfile& force, double t0,
                                            double dt, std::array<ReferenceKnot, K>& out) noexcept {
  static_assert(K >= 1, "a horizon has at least its initial knot");
  if (!std::isfinite(t0) || !std::isfinite(dt) || !(dt > 0.0) ||
      !std::isfinite(t0 + static_cast<double>(K - 1) * dt)) {
    return ReferenceStatus::kNonFinite;
  }
  for (std::size_t k = 0; k < K; ++k) {
    const double t = t0 + static_cast<double>(k) * dt;
    out[k].path = path.sample(t);
    out[k].F_d = force.value(t);
  }
  return ReferenceStatus::kOk;
}

// Compiled once in horizon.cpp for the configured grid.
extern template ReferenceStatus sampleHorizon<config::horizon::kKnots + 1>(
    const Path&, const ForceProfile&, double, double, ConfigReferenceHorizon&) noexcept;

}  // namespace planner::reference
