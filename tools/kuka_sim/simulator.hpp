#pragma once
// The whole simulated cell: the MuJoCo plant (plant.hpp) driven through the robot's and the
// sensor's links (sim_link.hpp) on one of the two clocks, with the ground-truth log.
//
// One period k: the links send the monitoring message and the F/T record of the state at t_k and
// take the client's datagrams (lockstep: until the answer it owes has arrived; real time: until
// the period's absolute deadline); then the plant applies the robot's set point for one step to
// t_k + 1 ms. Set point: while commanding, the client's (torque mode: its torque overlay about
// its position; position mode: its position); otherwise the robot holds where the FRI side says,
// with its stiff position servo, as a Sunrise application holds the arm before and after the
// FRI motion (after it, with RobotHold::kCompliant, the application's compliant hold instead).
//
// The external torque in the monitoring message follows KUKA's definition (measured minus model
// torque): in statics that is -J^T F of the true contact force F on the tool.

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "config/tools/sim.hpp"
#include "config/tools/sim_link.hpp"
#include "rt/udp_socket.hpp"
#include "tools/kuka_sim/ft_mismatch.hpp"
#include "tools/kuka_sim/plant.hpp"
#include "tools/kuka_sim/sim_link.hpp"

namespace kuka_sim {

enum class ClockKind : std::uint8_t {
  kLockstep,  ///< one period per answered command (or per wall timeout): tests, fast runs
  kRealTime,  ///< one period per sendPeriod of wall time: demos, timing tests
  /// Lockstep (one period per answer) but no faster than real time: a client with a thread of
  /// its own in wall time (the firmware's planner) sees robot time close to wall time, and a
  /// late answer still costs nothing (tests of the real threads).
  kPaced,
};

[[nodiscard]] const char* toString(ClockKind clock) noexcept;

/// What the robot application does with the arm once the FRI motion has ended.
enum class RobotHold : std::uint8_t {
  kPosition,   ///< holds the arm's position with its stiff servo (a plain application)
  kCompliant,  ///< a Cartesian impedance hold soft along the tool axis (the README's application)
};

[[nodiscard]] const char* toString(RobotHold hold) noexcept;

struct SimulatorOptions {
  std::string model_path;  ///< MJCF of the cell (tools/kuka_sim/model/iiwa14_kuka_sim.xml)
  SurfaceParams surface;
  SimOptions plant;      ///< emulation gains, contact law and the arm's mismatch
  FtMismatchOptions ft;  ///< F/T bias and delay (its noise: link.rdt)
  SimLinkConfig link = defaultSimLinkConfig();
  ClockKind clock = ClockKind::kLockstep;
  RobotHold robot_hold = RobotHold::kPosition;  ///< after commanding (before it: the position)
  std::int64_t lockstep_timeout_ns = secondsToNsTruncated(config::sim_link::kLockstepWallTimeout);
  double duration_s = 0.0;                                ///< [s] simulated; 0 = until stopped
  std::optional<JointVector> start_q;                     ///< [rad] else the posture above the pad
  double start_clearance = config::sim::kStartClearance;  ///< [m]
  /// Else (and without start_q) a start drawn from this seed (randomStart).
  std::optional<std::uint64_t> start_seed;
  std::string truth_csv;                       ///< ground-truth log ("" = none)
  int truth_every = config::sim::kTruthEvery;  ///< [periods]
};

struct SimulatorSummary {
  ClockKind clock = ClockKind::kLockstep;
  double sim_seconds = 0.0;   ///< [s] simulated
  double wall_seconds = 0.0;  ///< [s] from the first period to the last
  std::uint64_t periods = 0;
  std::uint64_t commanded_periods = 0;  ///< periods the client's set point drove the arm
  std::uint64_t held_periods = 0;       ///< periods the robot held the arm
  RobotHold robot_hold = RobotHold::kPosition;
  std::uint64_t compliant_hold_periods = 0;  ///< of held_periods, in the compliant hold
  std::uint64_t torque_limited_periods = 0;  ///< some joint at tau_max
  std::uint64_t advanced_by_timeout = 0;     ///< lockstep periods with no answer in time
  std::uint64_t skipped_periods = 0;         ///< real time: periods lost to a late simulator
  std::uint64_t truth_rows = 0;
  bool stiffness_jumped = false;
  bool pad_removed = false;
  bool tool_pushed = false;  ///< the tool push acted (--tool-push-at)
  bool socket_error = false;
  /// The pad at the end of the run (after a stiffness jump, the jumped one): the truth that
  /// an identification from this run's logs is scored against.
  SurfaceParams pad;
  JointVector
      start_q{};     ///< [rad] where the arm started (--start-q, --start-seed or above the pad)
  SimOptions plant;  ///< contact law and mismatch of the run
  MujocoContactCalibration mujoco;  ///< the MuJoCo law's calibration (zeros for Hertz)
  FtMismatchOptions ft;             ///< F/T bias and delay
  double ft_force_sigma = 0.0;      ///< [N] F/T noise per force axis
  double ft_torque_sigma = 0.0;     ///< [N m] per torque axis
  SimLinkSummary link;
};

/// Writes the run summary as JSON (the fields of SimulatorSummary; the FRI, RDT and fault
/// counters by name; the final session state and quality as KUKA's names). False on an I/O error.
bool writeSummaryJson(const SimulatorSummary& summary, std::FILE* out);

class Simulator {
 public:
  /// Loads the model, puts the arm at its start posture and binds both sockets. Throws
  /// firmware::setup::SetupError with the reason: kConfiguration for the model, the
  /// posture or a setting, kIo for a socket or the truth file.
  explicit Simulator(const SimulatorOptions& options);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  [[nodiscard]] rt::Ipv4Endpoint robotEndpoint() const noexcept { return link_.robotEndpoint(); }
  [[nodiscard]] rt::Ipv4Endpoint sensorEndpoint() const noexcept { return link_.sensorEndpoint(); }
  /// Talk to another client (before run()).
  void setClient(rt::Ipv4Endpoint client) noexcept { link_.setClient(client); }
  /// The client has gone (SimLink::clientGone): a lockstep wait for its answer ends within a
  /// poll slice, not at the lockstep timeout. Thread-safe.
  void clientGone() noexcept { link_.clientGone(); }

  /// One period. False when the socket failed (see errorText()). No heap.
  bool step() noexcept;
  /// Periods until the duration has been simulated, `stop` becomes true or a socket fails.
  /// Flushes the ground-truth log at the end.
  SimulatorSummary run(const std::atomic<bool>* stop = nullptr) noexcept;
  /// Flushes the ground-truth log and returns the summary (for callers that drive step()).
  SimulatorSummary finish() noexcept;

  [[nodiscard]] SimulatorSummary summary() const noexcept;
  [[nodiscard]] double simTime() const noexcept;
  [[nodiscard]] bool finished() const noexcept;
  [[nodiscard]] const Plant& plant() const noexcept { return *plant_; }
  [[nodiscard]] const SimLink& link() const noexcept { return link_; }
  [[nodiscard]] const JointVector& startPosture() const noexcept { return q0_; }
  [[nodiscard]] const char* errorText() const noexcept { return link_.errorText(); }

 private:
  void applySetPoint() noexcept;
  void logTruth() noexcept;

  SimulatorOptions options_;
  std::unique_ptr<Plant> plant_;
  SimLink link_;
  LockstepClock lockstep_;
  RealTimeClock real_time_;
  JointVector q0_{};
  FtMismatch ft_mismatch_;
  PlantCommand command_;
  PlantState state_;
  firmware::link::Wrench wrench_{};
  std::unique_ptr<char[]> truth_buffer_;  // the log's stdio buffer (glibc ignores a size alone)
  std::FILE* truth_ = nullptr;
  bool started_ = false;
  std::int64_t wall_start_ns_ = 0;
  std::int64_t wall_last_ns_ = 0;
  SimulatorSummary counters_;
};

}  // namespace kuka_sim
