#pragma once
// A seeded random start of the arm (kuka_sim --start-seed): where a customer's arm may stand
// before a task, not where the header says. The tip centre at a random clearance above the
// task's contact point and a random offset in the pad's plane, the tool along -n, and a random
// null-space configuration: the nominal posture with its shoulder, elbow and wrist turns
// (joints 1, 3, 5, 7) turned at random before the IK from it (config::sim::kRandomStart*).
// Drawn again until every joint is inside its limits by the configured margin. Set-up code.

#include <cstdint>

#include "tools/kuka_sim/plant.hpp"

namespace kuka_sim {

struct RandomStart {
  JointVector q{};         ///< [rad]
  Vec3 tip{};              ///< [m] where q puts the tip centre (world)
  double clearance = 0.0;  ///< [m] of the tip centre above the contact point, along n
  int attempts = 0;        ///< draws it took
};

/// The start drawn from `seed` for a pad of unit normal `normal` through config::contact::kPoint.
/// Throws SetupError (configuration) if no draw fits in config::sim::kRandomStartAttempts.
[[nodiscard]] RandomStart randomStart(const Plant& plant, const Vec3& normal, std::uint64_t seed);

}  // namespace kuka_sim
