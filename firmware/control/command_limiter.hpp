#pragma once
// The joint position command the robot receives, made unable to jump (issue 16). In FRI torque
// mode the robot adds its own impedance K_j (q_cmd - q) - D_j qd outside the firmware's torque
// clamp: a q_cmd step is a torque step into the tissue. Whatever the phase asks for, q_cmd
//   1. follows the target's motion, and closes a gap to it (a plan switch, a reference restarted
//      elsewhere), at most at the joint speed limit, accelerating and braking at most at the
//      acceleration limit (braking curve v = sqrt(2 a |e|): it arrives without overshoot),
//   2. stays inside the joint limits less a margin (KUKA cuts the connection beyond them),
//   3. stays within a band of the measured joints (the impedance torque K_j band is bounded),
// the band last: it is the hard bound. Each limit that acts is counted per joint, and flagged
// per joint for the cycle's log. restart(q) puts the command on the measured joints at rest
// (libfranka's rule: the first command equals the measured state). Pure, no heap.

#include <array>
#include <cstdint>

#include "config/control.hpp"
#include "planner/model/robot_model.hpp"

namespace firmware::control {

using planner::model::kNq;
using planner::model::VecQ;

/// The limits (config::control by default; the position limits from the robot model).
struct CommandLimits {
  VecQ band = Eigen::Map<const VecQ>(config::control::kCommandBand.data());    ///< [rad]
  VecQ speed = Eigen::Map<const VecQ>(config::control::kCommandSpeed.data());  ///< [rad/s]
  VecQ accel = Eigen::Map<const VecQ>(config::control::kCommandAccel.data());  ///< [rad/s^2]
  /// [rad] speed and acceleration cuts count when they leave q_cmd farther than this from the
  /// target (the band and the joint limits count whenever they act).
  double report_tolerance = config::control::kCommandReportTolerance;
  VecQ q_min = VecQ::Zero();  ///< [rad] the robot's limits less config::control's margin
  VecQ q_max = VecQ::Zero();

  /// The config's limits, the joint limits the robot's less margin [rad] (the config's).
  [[nodiscard]] static CommandLimits fromConfig(
      const planner::model::RobotModel& robot,
      double margin = config::control::kCommandJointMargin) noexcept;
};

/// Which limit acted, per joint, bit i for joint i (the log's masks).
struct CommandFlags {
  std::uint8_t band = 0;      ///< held within the band of the measured joint
  std::uint8_t speed = 0;     ///< the speed limit (or the braking curve) cut the step
  std::uint8_t accel = 0;     ///< the acceleration limit cut the change of speed
  std::uint8_t position = 0;  ///< held inside the joint limits
  [[nodiscard]] std::uint8_t any() const noexcept { return band | speed | accel | position; }
};

/// Cycles each limit acted on, per joint.
struct CommandCounters {
  std::array<std::uint64_t, kNq> band{};
  std::array<std::uint64_t, kNq> speed{};
  std::array<std::uint64_t, kNq> accel{};
  std::array<std::uint64_t, kNq> position{};
};

class CommandLimiter {
 public:
  explicit CommandLimiter(const CommandLimits& limits) noexcept : limits_(limits) {}

  /// The command at rest on the measured joints `q` (a non-finite q is refused: the command
  /// stays where it was).
  void restart(const VecQ& q) noexcept;
  /// One cycle, dt [s] since the previous: the next q_cmd towards `target` [rad] given the
  /// measured `q`. Not started yet or a non-finite target: restart(q). A non-finite q or
  /// dt <= 0: the command stays. No heap.
  const VecQ& limit(const VecQ& target, const VecQ& q, double dt) noexcept;

  [[nodiscard]] const VecQ& command() const noexcept { return q_cmd_; }
  [[nodiscard]] const VecQ& speed() const noexcept { return v_; }
  [[nodiscard]] const CommandFlags& flags() const noexcept { return flags_; }
  [[nodiscard]] const CommandCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const CommandLimits& limits() const noexcept { return limits_; }

 private:
  CommandLimits limits_;
  VecQ q_cmd_ = VecQ::Zero();
  VecQ v_ = VecQ::Zero();       // [rad/s] of the command
  VecQ target_ = VecQ::Zero();  // the previous cycle's target (its motion passes)
  bool has_target_ = false;
  bool started_ = false;
  CommandFlags flags_;
  CommandCounters counters_;
};

}  // namespace firmware::control
