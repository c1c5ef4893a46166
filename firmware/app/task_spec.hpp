#pragma once
// What the firmware is asked to do: the task (path, force profile, length) and how it is
// executed (the paper's three cases).

#include <cstdint>

#include "config/config.hpp"
#include "planner/reference/force_profile.hpp"
#include "planner/reference/path.hpp"

namespace firmware::app {

/// How the task is executed (the paper's three cases).
enum class RunMode : std::uint8_t {
  kOffline,    ///< one plan of the whole task, no force control, no replanning
  kOfflineFc,  ///< one plan of the whole task with the admittance force control
  kMpcFc,      ///< asynchronous MPC with the admittance force control (the paper's method)
};

[[nodiscard]] constexpr const char* toString(RunMode mode) noexcept {
  switch (mode) {
    case RunMode::kOffline:
      return "offline";
    case RunMode::kOfflineFc:
      return "offline_fc";
    case RunMode::kMpcFc:
      return "mpc_fc";
  }
  return "unknown";
}

/// [s] the longest task the offline modes optimise (config::offline::kKnots knots).
inline constexpr double kOfflineMaxDuration = config::offline::kKnots * config::horizon::kDt;

/// The offline modes (the whole task optimised once, no replanning).
[[nodiscard]] constexpr bool isOffline(RunMode mode) noexcept {
  return mode == RunMode::kOffline || mode == RunMode::kOfflineFc;
}

/// The modes with the admittance force control.
[[nodiscard]] constexpr bool hasForceControl(RunMode mode) noexcept {
  return mode != RunMode::kOffline;
}

struct TaskSpec {
  planner::reference::Path path =
      planner::reference::Path::fromConfig(planner::reference::PathKind::kCircle);
  planner::reference::ForceProfile force =
      planner::reference::ForceProfile::fromConfig(planner::reference::ForceProfileKind::kConstant);
  double duration_s = config::task::kCirclePeriod;  ///< [s] of tracking
  RunMode mode = RunMode::kMpcFc;
};

/// The configured task of a path kind in mpc_fc: its path, its own force profile and length
/// (constant force for one period; probe and slide: config::sysid's force sine and cycles).
[[nodiscard]] TaskSpec configuredTask(planner::reference::PathKind kind);

}  // namespace firmware::app
