#include "firmware/supervisor/supervisor.hpp"

#include "config/control.hpp"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <limits>
#include <ostream>
#include <set>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "tests/support/no_alloc.hpp"

namespace {

using namespace firmware::supervisor;
using firmware::link::ConnectionQuality;
using firmware::link::SessionState;
using State = SupervisorState;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
/// [s] time in the state at the first step after entering it (one cycle).
constexpr double kOneCycleS = 0.001;

constexpr std::array<State, 7> kMotionStates{
    State::kApproach,  State::kDescend, State::kSettle,      State::kTrack,
    State::kForceHold, State::kRetract, State::kFaultRetract};

std::string camel(State s) {
  std::string out;
  bool upper = true;
  for (const char* c = toString(s); *c != '\0'; ++c) {
    if (*c == '_') {
      upper = true;
      continue;
    }
    out += upper ? static_cast<char>(std::toupper(static_cast<unsigned char>(*c))) : *c;
    upper = false;
  }
  return out;
}

/// The input that keeps a supervisor in state s: a healthy robot, session commanding at GOOD,
/// fresh F/T, a fresh plan, the tip where that phase has it, and nothing that moves it on.
SupervisorInput sitting(State s) {
  SupervisorInput in{
      .t_ns = 0,
      .session = SessionState::kCommandingActive,
      .quality = ConnectionQuality::kGood,
      .ft_fresh = true,
      .normal_force = 0.0,
      .settle_force = 0.0,
      .force_desired = 3.0,
      .approach_reached = false,
      .descent_depth = 0.0,
      .retract_reached = false,
      .plan_valid = true,
      .plan_finite = true,
      .plan_age_ns = 100 * kMs,
      .plan_horizon_ns = kS,
      .task_complete = false,
      .joint_margin = 0.5,
      .tip_plane_offset = 0.0,
      .tip_height = 0.05,
      .tracking_error = 0.001,
      .start_plan_ready = true,
      .start_gap = 0.001,
      .stop_requested = false,
  };
  switch (s) {
    case State::kWaitSession:
      in.session = SessionState::kCommandingWait;
      break;
    case State::kDescend:
      in.tip_height = 0.01;
      in.descent_depth = 0.01;
      break;
    case State::kSettle:  // pressing, but 1 N short of the desired force: not settling
      in.tip_height = -0.003;
      in.descent_depth = 0.023;
      in.normal_force = in.settle_force = 2.0;
      break;
    case State::kTrack:
    case State::kForceHold:
      in.tip_height = -0.004;
      in.descent_depth = 0.024;
      in.normal_force = in.settle_force = 3.0;
      in.tip_plane_offset = 0.03;
      break;
    case State::kRetract:
    case State::kFaultRetract:
      in.tip_height = 0.01;
      break;
    case State::kApproach:
    case State::kDone:
    case State::kHold:
      break;
  }
  return in;
}

/// A supervisor and the time of its next cycle (1 ms apart unless told otherwise).
class Rig {
 public:
  explicit Rig(const SupervisorLimits& limits = SupervisorLimits::fromConfig()) : sup(limits) {}

  /// One cycle at the current time; the clock then moves one cycle on.
  State step(SupervisorInput in) {
    in.t_ns = t;
    t += kMs;
    return sup.step(in);
  }
  /// One cycle at time t_ns (the clock continues from there).
  State stepAt(std::int64_t t_ns, const SupervisorInput& in) {
    t = t_ns;
    return step(in);
  }
  /// The time of the last cycle.
  [[nodiscard]] std::int64_t last() const { return t - kMs; }

  /// Drives along the nominal path (faults through a missing plan while tracking) until the
  /// supervisor has just entered `target`. False if it went elsewhere.
  bool driveTo(State target) {
    step(sitting(State::kWaitSession));
    if (target == State::kWaitSession) return sup.state() == target;
    step(sitting(State::kApproach));
    if (target == State::kApproach) return sup.state() == target;
    SupervisorInput in = sitting(State::kApproach);
    in.approach_reached = true;
    step(in);
    if (target == State::kDescend) return sup.state() == target;
    in = sitting(State::kDescend);
    in.normal_force = in.settle_force = 0.5;
    step(in);
    if (target == State::kSettle) return sup.state() == target;
    in = sitting(State::kSettle);
    in.normal_force = in.settle_force = 3.0;
    for (int i = 0; i < 1000 && sup.state() == State::kSettle; ++i) step(in);
    if (target == State::kTrack) return sup.state() == target;
    in = sitting(State::kTrack);
    if (target == State::kForceHold) {
      in.plan_valid = false;
      step(in);
      return sup.state() == target;
    }
    if (target == State::kRetract || target == State::kDone) {
      in.task_complete = true;
      step(in);
      if (target == State::kRetract) return sup.state() == target;
      in = sitting(State::kRetract);
      in.retract_reached = true;
      step(in);
      return sup.state() == target;
    }
    in.normal_force = 50.0;  // over the force limit
    step(in);
    if (target == State::kFaultRetract) return sup.state() == target;
    in = sitting(State::kFaultRetract);
    in.retract_reached = true;
    step(in);
    return sup.state() == target;
  }

  std::vector<Transition> drain() {
    std::vector<Transition> out;
    Transition tr;
    while (sup.popTransition(tr)) out.push_back(tr);
    return out;
  }

  Supervisor sup;
  std::int64_t t = 0;
};

void expectTransition(const Transition& tr, std::int64_t t_ns, State from, State to, Cause cause,
                      double value) {
  EXPECT_EQ(tr.t_ns, t_ns);
  EXPECT_EQ(tr.from, from) << toString(tr.from);
  EXPECT_EQ(tr.to, to) << toString(tr.to);
  EXPECT_EQ(tr.cause, cause) << toString(tr.cause);
  if (std::isnan(value)) {
    EXPECT_TRUE(std::isnan(tr.value)) << tr.value;
  } else if (std::isinf(value)) {
    EXPECT_EQ(tr.value, value);
  } else {
    EXPECT_NEAR(tr.value, value, 1e-9);
  }
}

// ----------------------------------------------------------------------------------------------
// The nominal run.
// ----------------------------------------------------------------------------------------------

TEST(Supervisor, NominalRunVisitsEveryStateToDoneWithTheRightCauses) {
  Rig run;
  Supervisor& sup = run.sup;
  EXPECT_EQ(sup.state(), State::kWaitSession);
  EXPECT_EQ(sup.lastCause(), Cause::kNone);
  EXPECT_EQ(sup.transitionCount(), 0U);

  EXPECT_EQ(run.stepAt(0, sitting(State::kWaitSession)), State::kWaitSession);
  EXPECT_FALSE(sup.commanding());
  EXPECT_EQ(run.stepAt(5 * kMs, sitting(State::kApproach)), State::kApproach);
  EXPECT_TRUE(sup.commanding());

  SupervisorInput in = sitting(State::kApproach);
  EXPECT_EQ(run.stepAt(kS, in), State::kApproach);
  in.approach_reached = true;
  EXPECT_EQ(run.stepAt(5 * kMs + 2 * kS, in), State::kDescend);

  in = sitting(State::kDescend);
  in.normal_force = in.settle_force = 0.29;  // below the contact threshold
  EXPECT_EQ(run.stepAt(3 * kS, in), State::kDescend);
  in.normal_force = in.settle_force = 0.5;
  const std::int64_t t_contact = 5 * kMs + 3 * kS;
  EXPECT_EQ(run.stepAt(t_contact, in), State::kSettle);

  // In tolerance from the next cycle on: settled after the hold time of 0.2 s.
  in = sitting(State::kSettle);
  in.normal_force = in.settle_force = 3.1;
  const std::int64_t t_first_in_tolerance = t_contact + kMs;
  run.t = t_first_in_tolerance;
  while (run.t < t_first_in_tolerance + 200 * kMs) EXPECT_EQ(run.step(in), State::kSettle);
  const std::int64_t t_settled = run.t;
  EXPECT_EQ(run.step(in), State::kTrack);

  in = sitting(State::kTrack);
  EXPECT_EQ(run.stepAt(t_settled + kS, in), State::kTrack);
  in.task_complete = true;
  const std::int64_t t_complete = t_settled + 1500 * kMs;
  EXPECT_EQ(run.stepAt(t_complete, in), State::kRetract);
  EXPECT_TRUE(sup.commanding());

  in = sitting(State::kRetract);
  EXPECT_EQ(run.stepAt(t_complete + 100 * kMs, in), State::kRetract);
  in.retract_reached = true;
  EXPECT_EQ(run.stepAt(t_complete + 500 * kMs, in), State::kDone);
  EXPECT_FALSE(sup.commanding());
  EXPECT_FALSE(sup.faulted());
  EXPECT_EQ(sup.faultCause(), Cause::kNone);
  EXPECT_EQ(sup.lastCause(), Cause::kRetracted);

  const std::vector<Transition> log = run.drain();
  ASSERT_EQ(log.size(), 7U);
  expectTransition(log[0], 0, State::kWaitSession, State::kWaitSession, Cause::kStarted, 0.0);
  expectTransition(log[1], 5 * kMs, State::kWaitSession, State::kApproach, Cause::kSessionReady,
                   static_cast<double>(ConnectionQuality::kGood));
  expectTransition(log[2], 5 * kMs + 2 * kS, State::kApproach, State::kDescend,
                   Cause::kApproachReached, 2.0);
  expectTransition(log[3], t_contact, State::kDescend, State::kSettle, Cause::kContact, 0.5);
  expectTransition(log[4], t_settled, State::kSettle, State::kTrack, Cause::kForceSettled, 3.1);
  expectTransition(log[5], t_complete, State::kTrack, State::kRetract, Cause::kTaskComplete, 1.5);
  expectTransition(log[6], t_complete + 500 * kMs, State::kRetract, State::kDone, Cause::kRetracted,
                   0.5);
  EXPECT_EQ(sup.transitionCount(), 7U);
  EXPECT_EQ(sup.droppedTransitions(), 0U);
  Transition none;
  EXPECT_FALSE(sup.popTransition(none));
}

TEST(Supervisor, CommandsMotionOnlyFromApproachToFaultRetract) {
  const std::array<std::pair<State, bool>, 9> expected{{{State::kWaitSession, false},
                                                        {State::kApproach, true},
                                                        {State::kDescend, true},
                                                        {State::kSettle, true},
                                                        {State::kTrack, true},
                                                        {State::kRetract, true},
                                                        {State::kDone, false},
                                                        {State::kFaultRetract, true},
                                                        {State::kHold, false}}};
  for (const auto& [state, commanding] : expected) {
    Rig run;
    ASSERT_TRUE(run.driveTo(state)) << toString(state);
    EXPECT_EQ(run.sup.commanding(), commanding) << toString(state);
  }
}

TEST(Supervisor, WaitsForCommandingActiveGoodQualityAndFreshForceData) {
  Rig run;
  SupervisorInput in = sitting(State::kApproach);
  in.session = SessionState::kMonitoringReady;
  EXPECT_EQ(run.step(in), State::kWaitSession);
  in = sitting(State::kApproach);
  in.ft_fresh = false;
  EXPECT_EQ(run.step(in), State::kWaitSession);
  in = sitting(State::kApproach);
  in.quality = ConnectionQuality::kFair;
  EXPECT_EQ(run.step(in), State::kWaitSession);
  in = sitting(State::kApproach);
  in.session_configured = false;
  EXPECT_EQ(run.step(in), State::kWaitSession);
  in = sitting(State::kApproach);
  in.quality = ConnectionQuality::kExcellent;
  EXPECT_EQ(run.step(in), State::kApproach);
  EXPECT_EQ(run.sup.lastCause(), Cause::kSessionReady);
}

TEST(Supervisor, WaitingIgnoresWhatOnlyMattersWhileMoving) {
  Rig run;
  SupervisorInput in = sitting(State::kWaitSession);
  in.session = SessionState::kIdle;
  in.quality = ConnectionQuality::kPoor;
  in.ft_fresh = false;
  in.normal_force = in.settle_force = kNaN;
  in.joint_margin = -1.0;
  in.tip_height = kNaN;
  in.plan_valid = false;
  in.tracking_error = 1.0;
  for (int i = 0; i < 100; ++i) EXPECT_EQ(run.step(in), State::kWaitSession);
  EXPECT_EQ(run.sup.transitionCount(), 1U);  // kStarted only
  EXPECT_FALSE(run.sup.faulted());
}

TEST(Supervisor, MinimumQualityComesFromTheLimits) {
  SupervisorLimits limits = SupervisorLimits::fromConfig();
  limits.min_quality = ConnectionQuality::kExcellent;
  Rig run(limits);
  EXPECT_EQ(run.step(sitting(State::kApproach)), State::kWaitSession);  // GOOD is not enough
  SupervisorInput in = sitting(State::kApproach);
  in.quality = ConnectionQuality::kExcellent;
  EXPECT_EQ(run.step(in), State::kApproach);
  EXPECT_EQ(run.step(sitting(State::kApproach)), State::kHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kFriQuality);
}

// ----------------------------------------------------------------------------------------------
// Every fault from every state where it applies.
// ----------------------------------------------------------------------------------------------

struct FaultPath {
  std::string name;
  State from;
  void (*inject)(SupervisorInput&);
  Cause cause;
  double value;  ///< expected in the transition (NaN: NaN)
  State to;
  /// Persisting, the fault also stops the fault retract it started (its own checks).
  bool stops_the_retract = false;
};

struct FaultKind {
  const char* name;
  void (*inject)(SupervisorInput&);
  Cause cause;
  double value;
  std::vector<State> states;
  bool link;  ///< answered by a hold (the link, the speeds, the fault retract's own checks)
};

std::vector<FaultPath> faultPaths() {
  const std::vector<State> all(kMotionStates.begin(), kMotionStates.end());
  const std::vector<State> not_fault_retract{State::kApproach, State::kDescend,   State::kSettle,
                                             State::kTrack,    State::kForceHold, State::kRetract};
  const std::vector<FaultKind> kinds{
      {"SessionLost", [](SupervisorInput& in) { in.session = SessionState::kCommandingWait; },
       Cause::kSessionLost, static_cast<double>(SessionState::kCommandingWait), all, true},
      {"SessionIdle", [](SupervisorInput& in) { in.session = SessionState::kIdle; },
       Cause::kSessionLost, static_cast<double>(SessionState::kIdle), all, true},
      {"QualityFair", [](SupervisorInput& in) { in.quality = ConnectionQuality::kFair; },
       Cause::kFriQuality, static_cast<double>(ConnectionQuality::kFair), all, true},
      {"QualityPoor", [](SupervisorInput& in) { in.quality = ConnectionQuality::kPoor; },
       Cause::kFriQuality, static_cast<double>(ConnectionQuality::kPoor), all, true},
      {"ForcePressing", [](SupervisorInput& in) { in.normal_force = in.settle_force = 10.5; },
       Cause::kForceLimit, 10.5, not_fault_retract, false},
      {"ForcePulling", [](SupervisorInput& in) { in.normal_force = in.settle_force = -10.5; },
       Cause::kForceLimit, -10.5, not_fault_retract, false},
      {"ForceNaN", [](SupervisorInput& in) { in.normal_force = in.settle_force = kNaN; },
       Cause::kForceLimit, kNaN, not_fault_retract, false},
      {"ForceInf", [](SupervisorInput& in) { in.normal_force = in.settle_force = kInf; },
       Cause::kForceLimit, kInf, not_fault_retract, false},
      // The whole force vector: a side push over the limit with F_n well inside it.
      {"ForceVectorOverTheLimit", [](SupervisorInput& in) { in.force_norm = 10.5; },
       Cause::kForceLimit, 10.5, not_fault_retract, false},
      {"ForceNormNaN", [](SupervisorInput& in) { in.force_norm = kNaN; }, Cause::kForceLimit, kNaN,
       not_fault_retract, false},
      {"TangentialForce", [](SupervisorInput& in) { in.tangential_force = 5.5; },
       Cause::kTangentialForce, 5.5, not_fault_retract, false},
      {"TangentialForceNaN", [](SupervisorInput& in) { in.tangential_force = kNaN; },
       Cause::kTangentialForce, kNaN, not_fault_retract, false},
      {"ToolTorque", [](SupervisorInput& in) { in.tool_torque = 0.35; }, Cause::kToolTorque, 0.35,
       not_fault_retract, false},
      {"ToolTorqueNaN", [](SupervisorInput& in) { in.tool_torque = kNaN; }, Cause::kToolTorque,
       kNaN, not_fault_retract, false},
      {"FtStale", [](SupervisorInput& in) { in.ft_fresh = false; }, Cause::kFtStale, kOneCycleS,
       not_fault_retract, false},
      {"FtStatusFault",
       [](SupervisorInput& in) {
         in.ft_fresh = false;
         in.ft_fault = true;
       },
       Cause::kFtFault, kOneCycleS, not_fault_retract, false},
      {"FtFrozen",
       [](SupervisorInput& in) {
         in.ft_fresh = false;
         in.ft_frozen = true;
       },
       Cause::kFtFrozen, kOneCycleS, not_fault_retract, false},
      {"SessionNotAsConfigured", [](SupervisorInput& in) { in.session_configured = false; },
       Cause::kFriConfig, static_cast<double>(SessionState::kCommandingActive), all, true},
      {"JointNearLimit", [](SupervisorInput& in) { in.joint_margin = 0.05; }, Cause::kJointLimit,
       0.05, not_fault_retract, false},
      {"JointBeyondLimit", [](SupervisorInput& in) { in.joint_margin = -0.01; }, Cause::kJointLimit,
       -0.01, not_fault_retract, false},
      {"JointMarginNaN", [](SupervisorInput& in) { in.joint_margin = kNaN; }, Cause::kJointLimit,
       kNaN, not_fault_retract, false},
      {"TipFarInPlane", [](SupervisorInput& in) { in.tip_plane_offset = 0.16; },
       Cause::kWorkspaceLimit, 0.16, not_fault_retract, false},
      {"TipOffsetNaN", [](SupervisorInput& in) { in.tip_plane_offset = kNaN; },
       Cause::kWorkspaceLimit, kNaN, not_fault_retract, false},
      {"TipTooHigh", [](SupervisorInput& in) { in.tip_height = 0.36; }, Cause::kWorkspaceLimit,
       0.36, not_fault_retract, false},
      {"TipTooDeep", [](SupervisorInput& in) { in.tip_height = -0.03; }, Cause::kWorkspaceLimit,
       -0.03, not_fault_retract, false},
      {"TipHeightNaN", [](SupervisorInput& in) { in.tip_height = kNaN; }, Cause::kWorkspaceLimit,
       kNaN, not_fault_retract, false},
      {"PlanMissing",
       [](SupervisorInput& in) { in.plan_valid = false; },
       Cause::kPlanMissing,
       kOneCycleS,
       {State::kTrack},
       false},
      {"PlanNonFinite",
       [](SupervisorInput& in) { in.plan_finite = false; },
       Cause::kPlanNonFinite,
       kOneCycleS,
       {State::kTrack},
       false},
      {"PlanStale",
       [](SupervisorInput& in) { in.plan_age_ns = 1001 * kMs; },
       Cause::kPlanStale,
       1.001,
       {State::kTrack},
       false},
      {"PlanWithoutHorizon",
       [](SupervisorInput& in) { in.plan_horizon_ns = 0; },
       Cause::kPlanStale,
       0.1,
       {State::kTrack},
       false},
      // Speeds: the arm stopped where it is, in every motion state.
      {"JointTooFast", [](SupervisorInput& in) { in.joint_speed_ratio = 0.8; }, Cause::kJointSpeed,
       0.8, all, true},
      {"JointSpeedNaN", [](SupervisorInput& in) { in.joint_speed_ratio = kNaN; },
       Cause::kJointSpeed, kNaN, all, true},
      {"TipTooFast", [](SupervisorInput& in) { in.tip_speed = 0.3; }, Cause::kTipSpeed, 0.3, all,
       true},
      {"TipSpeedNaN", [](SupervisorInput& in) { in.tip_speed = kNaN; }, Cause::kTipSpeed, kNaN, all,
       true},
      {"TipRisingOffThePad",
       [](SupervisorInput& in) { in.tip_normal_speed = 0.12; },
       Cause::kTipSpeed,
       0.12,
       {State::kSettle, State::kTrack, State::kForceHold},
       true},
      {"TipSinkingIntoThePad",
       [](SupervisorInput& in) { in.tip_normal_speed = -0.12; },
       Cause::kTipSpeed,
       -0.12,
       {State::kSettle, State::kTrack, State::kForceHold},
       true},
      // The fault retract supervised: it cannot complete, it holds.
      {"JointAtHalfItsMarginInTheRetract",
       [](SupervisorInput& in) { in.joint_margin = 0.04; },
       Cause::kJointLimit,
       0.04,
       {State::kFaultRetract},
       true},
      {"TipAboveTheWorkspaceInTheRetract",
       [](SupervisorInput& in) { in.tip_height = 0.36; },
       Cause::kWorkspaceLimit,
       0.36,
       {State::kFaultRetract},
       true},
      {"TipIntoThePadInTheRetract",
       [](SupervisorInput& in) { in.tip_height = -0.03; },
       Cause::kWorkspaceLimit,
       -0.03,
       {State::kFaultRetract},
       true},
      {"DescentTooDeep",
       [](SupervisorInput& in) { in.descent_depth = 0.041; },
       Cause::kNoContact,
       0.041,
       {State::kDescend},
       false},
      {"DescentDepthNaN",
       [](SupervisorInput& in) { in.descent_depth = kNaN; },
       Cause::kNoContact,
       kNaN,
       {State::kDescend},
       false},
  };
  std::vector<FaultPath> paths;
  for (const FaultKind& k : kinds) {
    for (State s : k.states) {
      const bool plan = k.cause == Cause::kPlanMissing || k.cause == Cause::kPlanNonFinite ||
                        k.cause == Cause::kPlanStale || k.cause == Cause::kPlannerStalled;
      const State to = k.link ? State::kHold : plan ? State::kForceHold : State::kFaultRetract;
      // The fault retract's own immediate checks: a joint at half its margin, the tip out of the
      // workspace's heights (its force check waits kRetractForceTime: a test of its own).
      static const std::set<std::string_view> kStopTheRetract{
          "JointBeyondLimit", "JointMarginNaN", "TipTooHigh", "TipTooDeep", "TipHeightNaN"};
      paths.push_back({std::string(k.name) + "From" + camel(s), s, k.inject, k.cause, k.value, to,
                       kStopTheRetract.contains(k.name)});
    }
  }
  return paths;
}

// gtest's name for a parameter's printer.
void PrintTo(  // NOLINT(readability-identifier-naming)
    const FaultPath& p, std::ostream* os) {
  *os << p.name;
}

class FaultPathTest : public ::testing::TestWithParam<FaultPath> {};

TEST_P(FaultPathTest, EndsInHoldWithTheCauseAndValue) {
  const FaultPath& p = GetParam();
  Rig run;
  ASSERT_TRUE(run.driveTo(p.from));
  const Cause earlier_fault = run.sup.faultCause();  // kPlanMissing when from FaultRetract
  run.drain();

  SupervisorInput in = sitting(p.from);
  p.inject(in);
  EXPECT_EQ(run.step(in), p.to);
  EXPECT_EQ(run.sup.lastCause(), p.cause);
  EXPECT_TRUE(run.sup.faulted());
  EXPECT_EQ(run.sup.faultCause(), isFault(earlier_fault) ? earlier_fault : p.cause);
  std::vector<Transition> log = run.drain();
  ASSERT_EQ(log.size(), 1U);
  expectTransition(log[0], run.last(), p.from, p.to, p.cause, p.value);

  if (p.to == State::kForceHold) {
    // The plan lost: the force held for its time, then the fault retract (the run's fault
    // stays the plan's).
    const std::int64_t entered = run.last();
    const std::int64_t hold = config::time::secondsToNs(config::supervisor::kForceHoldTime);
    EXPECT_EQ(run.stepAt(entered + hold, in), State::kForceHold);
    EXPECT_TRUE(run.sup.commanding());
    EXPECT_EQ(run.stepAt(entered + hold + 1, in), State::kFaultRetract);
    EXPECT_EQ(run.sup.lastCause(), Cause::kForceHoldTimeout);
    EXPECT_EQ(run.sup.faultCause(), p.cause);
    SupervisorInput arrived = sitting(State::kFaultRetract);
    arrived.retract_reached = true;
    EXPECT_EQ(run.step(arrived), State::kHold);
  }
  if (p.to == State::kFaultRetract && p.stops_the_retract) {
    // The retract cannot complete: it holds, on the same cause.
    EXPECT_EQ(run.step(in), State::kHold);
    EXPECT_EQ(run.sup.lastCause(), p.cause);
    EXPECT_EQ(run.sup.faultCause(), isFault(earlier_fault) ? earlier_fault : p.cause);
  } else if (p.to == State::kFaultRetract) {
    // The fault persisting does not restart the retract; arriving ends it in Hold.
    EXPECT_EQ(run.step(in), State::kFaultRetract);
    SupervisorInput arrived = sitting(State::kFaultRetract);
    arrived.retract_reached = true;
    EXPECT_EQ(run.step(arrived), State::kHold);
    log = run.drain();
    ASSERT_EQ(log.size(), 1U);
    expectTransition(log[0], run.last(), State::kFaultRetract, State::kHold, Cause::kRetracted,
                     2 * kOneCycleS);
    EXPECT_EQ(run.sup.faultCause(), isFault(earlier_fault) ? earlier_fault : p.cause);
    EXPECT_TRUE(run.sup.faulted());
  }
  EXPECT_FALSE(run.sup.commanding());
}

INSTANTIATE_TEST_SUITE_P(EveryApplicableState, FaultPathTest, ::testing::ValuesIn(faultPaths()),
                         [](const ::testing::TestParamInfo<FaultPath>& test) {
                           return test.param.name;
                         });

// ----------------------------------------------------------------------------------------------
// Faults that must not fire where they do not apply.
// ----------------------------------------------------------------------------------------------

struct QuietCase {
  std::string name;
  State in_state;
  void (*inject)(SupervisorInput&);
};

std::vector<QuietCase> quietCases() {
  struct Kind {
    const char* name;
    void (*inject)(SupervisorInput&);
    std::vector<State> states;
  };
  const std::vector<State> not_tracking{State::kApproach,  State::kDescend, State::kSettle,
                                        State::kForceHold, State::kRetract, State::kFaultRetract};
  const std::vector<State> all_motion(kMotionStates.begin(), kMotionStates.end());
  const std::vector<Kind> kinds{
      {"PlanMissing", [](SupervisorInput& in) { in.plan_valid = false; }, not_tracking},
      {"PlanNonFinite", [](SupervisorInput& in) { in.plan_finite = false; }, not_tracking},
      {"PlanStale", [](SupervisorInput& in) { in.plan_age_ns = 10 * kS; }, not_tracking},
      {"TrackingError", [](SupervisorInput& in) { in.tracking_error = 0.5; }, not_tracking},
      {"TrackingErrorNaN", [](SupervisorInput& in) { in.tracking_error = kNaN; }, not_tracking},
      {"DescentDepth",
       [](SupervisorInput& in) { in.descent_depth = 1.0; },
       {State::kApproach, State::kSettle, State::kTrack, State::kRetract, State::kFaultRetract}},
      {"NoForce",  // contact lost applies once in contact: settle, tracking, the force hold
       [](SupervisorInput& in) { in.normal_force = in.settle_force = 0.0; },
       {State::kApproach, State::kRetract, State::kFaultRetract}},
      // A fault retract is not restarted by further faults, and it may start inside the motion
      // checks' margins (it answers them): only half the joint margin and the heights hold it.
      {"FtStale", [](SupervisorInput& in) { in.ft_fresh = false; }, {State::kFaultRetract}},
      {"JointNearLimit",
       [](SupervisorInput& in) { in.joint_margin = 0.05; },
       {State::kFaultRetract}},
      {"TipFarInPlane",
       [](SupervisorInput& in) { in.tip_plane_offset = 0.16; },
       {State::kFaultRetract}},
      // The pad's own motion in contact; the moves' speeds.
      {"TipRisingWithThePad",
       [](SupervisorInput& in) { in.tip_normal_speed = 0.063; },  // 5 mm at 2 Hz
       all_motion},
      {"TipMovingAtTheMovesSpeed", [](SupervisorInput& in) { in.tip_speed = 0.05; }, all_motion},
      {"JointsAtTheCommandSpeedLimit",
       [](SupervisorInput& in) { in.joint_speed_ratio = config::control::kCommandSpeedFraction; },
       all_motion},
      {"TipFastAlongTheNormalOutOfContact",
       [](SupervisorInput& in) { in.tip_normal_speed = 0.2; },
       {State::kApproach, State::kDescend, State::kRetract, State::kFaultRetract}},
      {"StopRequest",
       [](SupervisorInput& in) { in.stop_requested = true; },
       {State::kRetract, State::kFaultRetract}},
      {"TaskComplete",
       [](SupervisorInput& in) { in.task_complete = true; },
       {State::kApproach, State::kDescend, State::kSettle, State::kForceHold}},
      {"RetractReached",
       [](SupervisorInput& in) { in.retract_reached = true; },
       {State::kApproach, State::kDescend, State::kSettle, State::kTrack, State::kForceHold}},
      {"PlannerStalled", [](SupervisorInput& in) { in.planner_heartbeat_age_ns = 10 * kS; },
       not_tracking},
  };
  std::vector<QuietCase> cases;
  for (const Kind& k : kinds) {
    for (State s : k.states) cases.push_back({std::string(k.name) + "In" + camel(s), s, k.inject});
  }
  return cases;
}

// gtest's name for a parameter's printer.
void PrintTo(  // NOLINT(readability-identifier-naming)
    const QuietCase& c, std::ostream* os) {
  *os << c.name;
}

class QuietTest : public ::testing::TestWithParam<QuietCase> {};

TEST_P(QuietTest, StaysInTheStateForASecond) {
  const QuietCase& c = GetParam();
  Rig run;
  ASSERT_TRUE(run.driveTo(c.in_state));
  const std::uint64_t transitions = run.sup.transitionCount();
  const Cause cause = run.sup.lastCause();
  SupervisorInput in = sitting(c.in_state);
  c.inject(in);
  // 1 s: below every phase timeout, past the tracking grace and contact-lost times (the force
  // hold ends at its time: 0.4 s there).
  const int cycles = c.in_state == State::kForceHold ? 400 : 1000;
  for (int i = 0; i < cycles; ++i) ASSERT_EQ(run.step(in), c.in_state) << "cycle " << i;
  EXPECT_EQ(run.sup.transitionCount(), transitions);
  EXPECT_EQ(run.sup.lastCause(), cause);
}

INSTANTIATE_TEST_SUITE_P(WhereTheyDoNotApply, QuietTest, ::testing::ValuesIn(quietCases()),
                         [](const ::testing::TestParamInfo<QuietCase>& test) {
                           return test.param.name;
                         });

TEST(Supervisor, TerminalStatesIgnoreEverything) {
  for (State terminal : {State::kDone, State::kHold}) {
    Rig run;
    ASSERT_TRUE(run.driveTo(terminal));
    const std::uint64_t transitions = run.sup.transitionCount();
    const bool faulted = run.sup.faulted();
    SupervisorInput in = sitting(State::kApproach);
    in.session = SessionState::kIdle;
    in.normal_force = in.settle_force = kNaN;
    in.stop_requested = true;
    EXPECT_EQ(run.step(in), terminal);
    EXPECT_EQ(run.step(sitting(State::kApproach)), terminal);  // a session ready again
    EXPECT_EQ(run.sup.transitionCount(), transitions);
    EXPECT_EQ(run.sup.faulted(), faulted);
    EXPECT_FALSE(run.sup.commanding());
  }
}

// ----------------------------------------------------------------------------------------------
// Priorities: the first failing check wins, faults before progress.
// ----------------------------------------------------------------------------------------------

TEST(Supervisor, LinkLossOutranksEveryOtherFault) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.session = SessionState::kMonitoringReady;
  in.normal_force = in.settle_force = 20.0;
  in.ft_fresh = false;
  in.joint_margin = 0.0;
  in.plan_valid = false;
  EXPECT_EQ(run.step(in), State::kHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kSessionLost);
}

// A robot that ends commanding on a POOR link reports both in one message: the quality is why.
TEST(Supervisor, APoorLinkIsWhyTheSessionEnded) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.session = SessionState::kMonitoringWait;
  in.quality = ConnectionQuality::kPoor;
  EXPECT_EQ(run.step(in), State::kHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kFriQuality);
  // Ended at FAIR, the robot had another reason (its command timeout): the session's loss.
  Rig fair;
  ASSERT_TRUE(fair.driveTo(State::kTrack));
  in.quality = ConnectionQuality::kFair;
  EXPECT_EQ(fair.step(in), State::kHold);
  EXPECT_EQ(fair.sup.lastCause(), Cause::kSessionLost);
}

TEST(Supervisor, ASessionNotAsConfiguredOutranksItsState) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.session = SessionState::kMonitoringReady;
  in.session_configured = false;
  EXPECT_EQ(run.step(in), State::kHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kFriConfig);
}

// The F/T's own diagnosis names the fault; without one, no fresh data is stale. A fault bit
// outranks a frozen reading (both can hold: a faulted sensor's counts may stop).
TEST(Supervisor, FtFaultsAreNamedByTheSensorsDiagnosis) {
  for (const auto& [fault, frozen, cause] :
       {std::tuple{false, false, Cause::kFtStale}, std::tuple{true, false, Cause::kFtFault},
        std::tuple{false, true, Cause::kFtFrozen}, std::tuple{true, true, Cause::kFtFault}}) {
    Rig run;
    ASSERT_TRUE(run.driveTo(State::kTrack));
    SupervisorInput in = sitting(State::kTrack);
    in.ft_fresh = false;
    in.ft_fault = fault;
    in.ft_frozen = frozen;
    EXPECT_EQ(run.step(in), State::kFaultRetract);
    EXPECT_EQ(run.sup.lastCause(), cause);
  }
  // Fresh data wins over stale flags (the diagnosis only says why it is not fresh).
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.ft_fault = in.ft_frozen = true;
  EXPECT_EQ(run.step(in), State::kTrack);
}

TEST(Supervisor, ChecksInPriorityOrder) {
  // All faults at once; each round clears the one the round before reported.
  SupervisorInput in = sitting(State::kTrack);
  in.normal_force = in.settle_force = 20.0;
  in.ft_fresh = false;
  in.joint_margin = 0.0;
  in.tip_height = 1.0;
  in.plan_valid = false;
  in.task_complete = true;
  const std::array<Cause, 5> expected{Cause::kForceLimit, Cause::kFtStale, Cause::kJointLimit,
                                      Cause::kWorkspaceLimit, Cause::kPlanMissing};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    Rig run;
    ASSERT_TRUE(run.driveTo(State::kTrack));
    // The plan's fault falls back to the force hold, the others retract.
    EXPECT_EQ(run.step(in), i == 4 ? State::kForceHold : State::kFaultRetract);
    EXPECT_EQ(run.sup.lastCause(), expected[i]) << toString(run.sup.lastCause());
    switch (i) {  // clear the fault just seen
      case 0:
        in.normal_force = in.settle_force = 3.0;
        break;
      case 1:
        in.ft_fresh = true;
        break;
      case 2:
        in.joint_margin = 0.5;
        break;
      case 3:
        in.tip_height = 0.0;
        break;
      default:
        break;
    }
  }
}

TEST(Supervisor, TheForceVectorsLimitsHoldAtTheirValues) {
  const SupervisorLimits lim = SupervisorLimits::fromConfig();
  SupervisorInput in = sitting(State::kTrack);
  in.force_norm = lim.force_limit;
  in.tangential_force = lim.max_tangential_force;
  in.tool_torque = lim.max_tool_torque;
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  EXPECT_EQ(run.step(in), State::kTrack);  // at the limits: within them
  // The force limit before the tangential force before the torque.
  in.force_norm = std::nextafter(lim.force_limit, 1e9);
  in.tangential_force = std::nextafter(lim.max_tangential_force, 1e9);
  in.tool_torque = std::nextafter(lim.max_tool_torque, 1e9);
  for (const Cause expected : {Cause::kForceLimit, Cause::kTangentialForce, Cause::kToolTorque}) {
    Rig r;
    ASSERT_TRUE(r.driveTo(State::kTrack));
    EXPECT_EQ(r.step(in), State::kFaultRetract);
    EXPECT_EQ(r.sup.lastCause(), expected) << toString(r.sup.lastCause());
    if (expected == Cause::kForceLimit) in.force_norm = lim.force_limit;
    if (expected == Cause::kTangentialForce) in.tangential_force = lim.max_tangential_force;
  }
}

TEST(Supervisor, TimeoutOutranksReachingTheApproachPoint) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kApproach));
  SupervisorInput in = sitting(State::kApproach);
  in.approach_reached = true;
  EXPECT_EQ(run.stepAt(run.sup.stateEnteredNs() + 30 * kS + 1, in), State::kFaultRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kApproachTimeout);
}

TEST(Supervisor, NoContactOutranksContactBeyondTheMaximumDepth) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kDescend));
  SupervisorInput in = sitting(State::kDescend);
  in.descent_depth = 0.05;
  in.normal_force = in.settle_force = 1.0;
  EXPECT_EQ(run.step(in), State::kFaultRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kNoContact);
}

// ----------------------------------------------------------------------------------------------
// Faults in the retracts.
// ----------------------------------------------------------------------------------------------

TEST(Supervisor, AForceFaultWhileRetractingTurnsItIntoAFaultRetract) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kRetract));
  SupervisorInput in = sitting(State::kRetract);
  in.normal_force = in.settle_force = 11.0;
  EXPECT_EQ(run.step(in), State::kFaultRetract);
  in = sitting(State::kFaultRetract);
  in.retract_reached = true;
  EXPECT_EQ(run.step(in), State::kHold);  // not Done: the run faulted
  EXPECT_EQ(run.sup.faultCause(), Cause::kForceLimit);
}

TEST(Supervisor, AFaultRetractStillOverTheForceLimitAfterItsTimeHolds) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kFaultRetract));  // entered on 50 N
  const std::int64_t entered = run.last();
  SupervisorInput in = sitting(State::kFaultRetract);
  in.normal_force = in.settle_force = 15.0;  // the filtered force lags the true one
  const std::int64_t hold = config::time::secondsToNs(config::supervisor::kRetractForceTime);
  EXPECT_EQ(run.stepAt(entered + hold, in), State::kFaultRetract);
  EXPECT_EQ(run.stepAt(entered + hold + 1, in), State::kHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kForceLimit);
  // Under the limit by then, it goes on.
  Rig calm;
  ASSERT_TRUE(calm.driveTo(State::kFaultRetract));
  in.normal_force = in.settle_force = 9.0;
  EXPECT_EQ(calm.stepAt(calm.last() + 2 * hold, in), State::kFaultRetract);
  in.normal_force = in.settle_force = kNaN;
  EXPECT_EQ(calm.step(in), State::kHold) << "a non-finite force is over it";
}

TEST(Supervisor, AnFtDisagreeingWithTheRobotRetractsAfterItsTime) {
  const std::int64_t time = config::time::secondsToNs(config::supervisor::kFtDisagreementTime);
  for (const State s : {State::kApproach, State::kSettle, State::kTrack}) {
    SCOPED_TRACE(toString(s));
    Rig run;
    ASSERT_TRUE(run.driveTo(s));
    SupervisorInput in = sitting(s);
    in.ft_cross_checked = true;
    in.ft_disagreement = 1.6;  // a -1 N bias on each axis is 1.7 N
    const std::int64_t from = run.t;
    EXPECT_EQ(run.stepAt(from, in), s);
    EXPECT_EQ(run.stepAt(from + time, in), s);
    EXPECT_EQ(run.stepAt(from + time + 1, in), State::kFaultRetract);
    EXPECT_EQ(run.sup.lastCause(), Cause::kFtDisagrees);
  }
}

// Before any motion: in free air the F/T reads ~0 after its tare, the robot's external torque
// the error of its own model (a wrong load in Sunrise). Disagreeing for the disagreement time
// before the session is ready, the run ends in the hold, the cause named, the arm not moved. A
// session ready sooner starts the approach, where the same disagreement retracts (the FR).
TEST(Supervisor, AnFtDisagreeingWithTheRobotBeforeTheApproachHolds) {
  const std::int64_t time = config::time::secondsToNs(config::supervisor::kFtDisagreementTime);
  Rig run;
  SupervisorInput in = sitting(State::kWaitSession);
  in.ft_cross_checked = true;
  in.ft_disagreement = 4.0;
  EXPECT_EQ(run.stepAt(0, in), State::kWaitSession);
  EXPECT_EQ(run.stepAt(time, in), State::kWaitSession);
  EXPECT_EQ(run.stepAt(time + 1, in), State::kHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kFtDisagrees);
  EXPECT_FALSE(run.sup.commanding());
  // Brief, then within the bound: the approach begins as ever.
  Rig brief;
  in.ft_disagreement = 4.0;
  EXPECT_EQ(brief.stepAt(0, in), State::kWaitSession);
  in.ft_disagreement = 0.2;
  EXPECT_EQ(brief.stepAt(time / 2, in), State::kWaitSession);
  in.session = SessionState::kCommandingActive;
  EXPECT_EQ(brief.stepAt(2 * time, in), State::kApproach);
}

TEST(Supervisor, ABriefOrUncheckedDisagreementDoesNotFault) {
  const std::int64_t time = config::time::secondsToNs(config::supervisor::kFtDisagreementTime);
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.ft_cross_checked = true;
  const std::int64_t from = run.t;
  in.ft_disagreement = 3.0;
  EXPECT_EQ(run.stepAt(from, in), State::kTrack);
  in.ft_disagreement = 1.0;  // back within the bound: the timer starts again
  EXPECT_EQ(run.stepAt(from + time / 2, in), State::kTrack);
  in.ft_disagreement = 3.0;
  EXPECT_EQ(run.stepAt(from + time, in), State::kTrack);
  EXPECT_EQ(run.stepAt(from + 2 * time, in), State::kTrack);
  // Not checked (no external torque this cycle): the value does not count, the timer stops.
  in.ft_cross_checked = false;
  in.ft_disagreement = kNaN;
  for (int i = 0; i < 500; ++i) ASSERT_EQ(run.step(in), State::kTrack);
  // Checked and NaN: a disagreement.
  in.ft_cross_checked = true;
  const std::int64_t again = run.t;
  EXPECT_EQ(run.stepAt(again, in), State::kTrack);
  EXPECT_EQ(run.stepAt(again + time + 1, in), State::kFaultRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kFtDisagrees);
}

TEST(Supervisor, LongestRunFitsTheLogUndrained) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kRetract));
  SupervisorInput in = sitting(State::kRetract);
  in.ft_fresh = false;
  EXPECT_EQ(run.step(in), State::kFaultRetract);
  in.retract_reached = true;
  EXPECT_EQ(run.step(in), State::kHold);
  EXPECT_EQ(run.sup.transitionCount(), kLongestRun);
  EXPECT_EQ(run.sup.droppedTransitions(), 0U);
  const std::vector<Transition> log = run.drain();
  ASSERT_EQ(log.size(), kLongestRun);
  EXPECT_EQ(log.front().cause, Cause::kStarted);
  EXPECT_EQ(log[6].cause, Cause::kFtStale);
  EXPECT_EQ(log.back().cause, Cause::kRetracted);
}

TEST(Supervisor, LinkLossDuringAFaultRetractHoldsAtOnce) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kFaultRetract));
  SupervisorInput in = sitting(State::kFaultRetract);
  in.quality = ConnectionQuality::kFair;
  EXPECT_EQ(run.step(in), State::kHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kFriQuality);
  EXPECT_EQ(run.sup.faultCause(), Cause::kForceLimit);  // the first fault of the run
}

// ----------------------------------------------------------------------------------------------
// Settle.
// ----------------------------------------------------------------------------------------------

TEST(Supervisor, SettleNeedsTheForceInToleranceContinuously) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kSettle));
  const std::int64_t t_start = run.t;
  SupervisorInput in = sitting(State::kSettle);
  in.normal_force = in.settle_force = 3.25;
  for (int i = 0; i < 150; ++i) ASSERT_EQ(run.step(in), State::kSettle);
  in.normal_force = in.settle_force = 3.35;  // one cycle out of tolerance restarts the hold
  ASSERT_EQ(run.step(in), State::kSettle);
  in.normal_force = in.settle_force = 2.8;
  const std::int64_t t_back = run.t;
  while (run.t < t_back + 200 * kMs) ASSERT_EQ(run.step(in), State::kSettle) << run.t - t_start;
  EXPECT_EQ(run.step(in), State::kTrack);
  EXPECT_EQ(run.last(), t_back + 200 * kMs);
  EXPECT_EQ(run.sup.lastCause(), Cause::kForceSettled);
}

TEST(Supervisor, SettlesOnTheFilteredForceWhileTheRawForceSwings) {
  // A pulsing surface: the raw force swings +-0.8 N at 1 Hz (beyond the tolerance most of the
  // time), the settle force (the caller's low-pass) stays within it: settled after the hold.
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kSettle));
  SupervisorInput in = sitting(State::kSettle);
  in.settle_force = 3.1;
  const std::int64_t t0 = run.t;
  State s = State::kSettle;
  while (s == State::kSettle && run.t < t0 + 1000 * kMs) {
    in.normal_force =
        3.0 + 0.8 * std::sin(2 * 3.141592653589793 * 1e-9 * static_cast<double>(run.t - t0));
    s = run.step(in);
  }
  EXPECT_EQ(s, State::kTrack);
  EXPECT_LE(run.t - t0, 202 * kMs);
}

TEST(Supervisor, SettlesOnTheDesiredForceOfTheInput) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kSettle));
  SupervisorInput in = sitting(State::kSettle);
  in.normal_force = in.settle_force = 2.0;  // 1 N off config's 3 N, on the input's target
  in.force_desired = 2.0;
  for (int i = 0; i < 201 && run.sup.state() == State::kSettle; ++i) run.step(in);
  EXPECT_EQ(run.sup.state(), State::kTrack);
}

TEST(Supervisor, SettledItWaitsForTheFirstPlanFromTheArmAsItIs) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kSettle));
  SupervisorInput in = sitting(State::kSettle);
  in.normal_force = in.settle_force = 3.0;
  in.start_plan_ready = false;
  for (int i = 0; i < 200; ++i) ASSERT_EQ(run.step(in), State::kSettle);
  EXPECT_FALSE(run.sup.forceSettled()) << "199 ms in tolerance: not yet";
  ASSERT_EQ(run.step(in), State::kSettle);
  EXPECT_TRUE(run.sup.forceSettled()) << "the caller now asks for the first plan";
  for (int i = 0; i < 300; ++i) ASSERT_EQ(run.step(in), State::kSettle);
  // A swing out of tolerance while the plan comes: settled stays (the request is not remade)...
  in.normal_force = in.settle_force = 3.5;
  ASSERT_EQ(run.step(in), State::kSettle);
  EXPECT_TRUE(run.sup.forceSettled());
  // ... but tracking waits for the force to be held in tolerance again.
  in.start_plan_ready = true;
  ASSERT_EQ(run.step(in), State::kSettle);
  in.normal_force = in.settle_force = 3.0;
  const std::int64_t t_back = run.t;
  while (run.t < t_back + 200 * kMs) ASSERT_EQ(run.step(in), State::kSettle);
  EXPECT_EQ(run.step(in), State::kTrack);
  EXPECT_EQ(run.sup.lastCause(), Cause::kForceSettled);
}

TEST(Supervisor, NoFirstPlanInTimeFaultsPlanMissing) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kSettle));
  SupervisorInput in = sitting(State::kSettle);
  in.normal_force = in.settle_force = 3.0;
  in.start_plan_ready = false;
  while (!run.sup.forceSettled()) ASSERT_EQ(run.step(in), State::kSettle);
  const std::int64_t settled = run.last();
  const auto timeout = static_cast<std::int64_t>(config::supervisor::kStartPlanTimeout * 1e9);
  EXPECT_EQ(run.stepAt(settled + timeout, in), State::kSettle);
  EXPECT_EQ(run.stepAt(settled + timeout + 1, in), State::kFaultRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kPlanMissing);
  EXPECT_NEAR(run.drain().back().value, config::supervisor::kStartPlanTimeout, 1e-6);
}

TEST(Supervisor, AFirstPlanOffTheMeasuredJointsFaultsStartMismatch) {
  for (const double gap : {config::supervisor::kMaxStartGap * 1.01, kNaN, kInf}) {
    Rig run;
    ASSERT_TRUE(run.driveTo(State::kSettle));
    SupervisorInput in = sitting(State::kSettle);
    in.normal_force = in.settle_force = 3.0;
    in.start_gap = gap;
    State s = State::kSettle;
    for (int i = 0; i < 1000 && s == State::kSettle; ++i) s = run.step(in);
    EXPECT_EQ(s, State::kFaultRetract) << gap;
    EXPECT_EQ(run.sup.lastCause(), Cause::kStartMismatch) << gap;
    EXPECT_EQ(run.sup.faultCause(), Cause::kStartMismatch);
  }
  // At the bound it tracks.
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kSettle));
  SupervisorInput in = sitting(State::kSettle);
  in.normal_force = in.settle_force = 3.0;
  in.start_gap = config::supervisor::kMaxStartGap;
  State s = State::kSettle;
  for (int i = 0; i < 1000 && s == State::kSettle; ++i) s = run.step(in);
  EXPECT_EQ(s, State::kTrack);
}

TEST(Supervisor, SettleTimesOutWhenTheForceNeverSettles) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kSettle));
  const std::int64_t entered = run.sup.stateEnteredNs();
  const SupervisorInput in = sitting(State::kSettle);  // 1 N short
  const auto timeout = static_cast<std::int64_t>(config::supervisor::kSettleTimeout * 1e9);
  EXPECT_EQ(run.stepAt(entered + timeout, in), State::kSettle);
  EXPECT_EQ(run.stepAt(entered + timeout + 1, in), State::kFaultRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kSettleTimeout);
  EXPECT_NEAR(run.drain().back().value, config::supervisor::kSettleTimeout, 1e-6);
}

// ----------------------------------------------------------------------------------------------
// Timeouts: none fires at its limit, each fires just past it.
// ----------------------------------------------------------------------------------------------

struct TimeoutCase {
  State state;
  std::int64_t limit_ns;
  Cause cause;
  State to;
};

// gtest's name for a parameter's printer.
void PrintTo(  // NOLINT(readability-identifier-naming)
    const TimeoutCase& c, std::ostream* os) {
  *os << toString(c.state);
}

class TimeoutTest : public ::testing::TestWithParam<TimeoutCase> {};

TEST_P(TimeoutTest, FiresJustPastTheLimit) {
  const TimeoutCase& c = GetParam();
  Rig run;
  ASSERT_TRUE(run.driveTo(c.state));
  const std::int64_t entered = run.sup.stateEnteredNs();
  const SupervisorInput in = sitting(c.state);
  EXPECT_EQ(run.stepAt(entered + c.limit_ns, in), c.state);
  EXPECT_EQ(run.stepAt(entered + c.limit_ns + 1, in), c.to);
  EXPECT_EQ(run.sup.lastCause(), c.cause);
  const std::vector<Transition> log = run.drain();
  expectTransition(log.back(), entered + c.limit_ns + 1, c.state, c.to, c.cause,
                   nsToSeconds(c.limit_ns + 1));
}

INSTANTIATE_TEST_SUITE_P(
    EveryPhase, TimeoutTest,
    ::testing::Values(
        TimeoutCase{State::kApproach, 30 * kS, Cause::kApproachTimeout, State::kFaultRetract},
        TimeoutCase{State::kDescend, 10 * kS, Cause::kDescendTimeout, State::kFaultRetract},
        TimeoutCase{State::kSettle,
                    static_cast<std::int64_t>(config::supervisor::kSettleTimeout * 1e9),
                    Cause::kSettleTimeout, State::kFaultRetract},
        TimeoutCase{State::kRetract, 10 * kS, Cause::kRetractTimeout, State::kHold},
        TimeoutCase{State::kFaultRetract, 10 * kS, Cause::kRetractTimeout, State::kHold}),
    [](const ::testing::TestParamInfo<TimeoutCase>& test) { return camel(test.param.state); });

TEST(Supervisor, TrackingHasNoTimeout) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  EXPECT_EQ(run.stepAt(run.t + 3600 * kS, sitting(State::kTrack)), State::kTrack);
}

// ----------------------------------------------------------------------------------------------
// Tracking: tracking error with its grace, contact lost with its hysteresis and grace, plan age.
// ----------------------------------------------------------------------------------------------

TEST(Supervisor, TrackingErrorCountsOnlyAfterTheGraceTime) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  const std::int64_t entered = run.sup.stateEnteredNs();
  SupervisorInput in = sitting(State::kTrack);
  in.tracking_error = 0.05;
  EXPECT_EQ(run.stepAt(entered + 499 * kMs, in), State::kTrack);
  EXPECT_EQ(run.stepAt(entered + 500 * kMs, in), State::kFaultRetract);
  expectTransition(run.drain().back(), entered + 500 * kMs, State::kTrack, State::kFaultRetract,
                   Cause::kTrackingError, 0.05);
}

TEST(Supervisor, TrackingErrorAtTheBoundIsAccepted) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.tracking_error = 0.02;
  EXPECT_EQ(run.stepAt(run.t + kS, in), State::kTrack);
  in.tracking_error = 0.0201;
  EXPECT_EQ(run.step(in), State::kFaultRetract);
}

TEST(Supervisor, NonFiniteTrackingErrorFaults) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.tracking_error = kNaN;
  EXPECT_EQ(run.stepAt(run.t + kS, in), State::kFaultRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kTrackingError);
}

TEST(Supervisor, ContactLostAfterItsGraceTime) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.normal_force = in.settle_force = 0.05;
  const std::int64_t t_low = run.t;
  while (run.t <= t_low + 100 * kMs) ASSERT_EQ(run.step(in), State::kTrack);
  EXPECT_EQ(run.step(in), State::kFaultRetract);
  expectTransition(run.drain().back(), t_low + 101 * kMs, State::kTrack, State::kFaultRetract,
                   Cause::kContactLost, 0.05);
}

// The pad taken away while the press settles: the tool fell 21 mm until the workspace floor
// caught it (a fresh-clone trial, kuka_sim --pad-remove-at in the settle). The settle watches
// the contact as the tracking does.
TEST(Supervisor, ContactLostInTheSettleAfterItsGraceTime) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kSettle));
  SupervisorInput in = sitting(State::kSettle);
  in.normal_force = in.settle_force = 0.05;
  const std::int64_t t_low = run.t;
  while (run.t <= t_low + 100 * kMs) ASSERT_EQ(run.step(in), State::kSettle);
  EXPECT_EQ(run.step(in), State::kFaultRetract);
  expectTransition(run.drain().back(), t_low + 101 * kMs, State::kSettle, State::kFaultRetract,
                   Cause::kContactLost, 0.05);
}

TEST(Supervisor, ABriefUnloadingRestartsTheContactLostTimer) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput low = sitting(State::kTrack);
  low.normal_force = 0.0;
  const SupervisorInput pressing = sitting(State::kTrack);
  for (int i = 0; i < 90; ++i) ASSERT_EQ(run.step(low), State::kTrack);
  ASSERT_EQ(run.step(pressing), State::kTrack);
  for (int i = 0; i < 90; ++i) ASSERT_EQ(run.step(low), State::kTrack);
  EXPECT_FALSE(run.sup.faulted());
}

// Noise about the lost threshold, never back to the contact threshold: still lost (the
// timer runs from the first low sample).
TEST(Supervisor, NoiseAboutTheLostThresholdDoesNotRestartTheContactLostTimer) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput below = sitting(State::kTrack), above = sitting(State::kTrack);
  below.normal_force = below.settle_force = 0.05;
  above.normal_force = above.settle_force = 0.2;
  const std::int64_t t_low = run.t;
  for (int i = 0; run.t <= t_low + 100 * kMs; ++i) {
    ASSERT_EQ(run.step(i % 2 == 0 ? below : above), State::kTrack) << i;
  }
  EXPECT_EQ(run.step(below), State::kFaultRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kContactLost);
}

TEST(Supervisor, ForceBetweenTheContactThresholdsIsStillContact) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.normal_force = in.settle_force =
      0.2;  // below the contact threshold, above the contact-lost one
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(run.step(in), State::kTrack);
}

TEST(Supervisor, AnMpcPlanIsStaleAfterTheMaximumAgeAndFallsBackToTheForceHold) {
  // Before, up to the whole horizon (1 s) of an old plan drove the arm.
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  const auto max_age = config::time::secondsToNs(config::supervisor::kMaxPlanAge);
  ASSERT_LT(max_age, in.plan_horizon_ns);
  in.plan_age_ns = max_age;
  EXPECT_EQ(run.step(in), State::kTrack);
  in.plan_age_ns = max_age + 1;
  EXPECT_EQ(run.step(in), State::kForceHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kPlanStale);
  EXPECT_TRUE(run.sup.commanding()) << "the force is held on the surface";
}

TEST(Supervisor, AFixedPlanIsValidToTheEndOfItsHorizon) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.plan_fixed = true;  // the offline modes' whole-task plan
  in.plan_age_ns = in.plan_horizon_ns;
  EXPECT_EQ(run.step(in), State::kTrack);
  in.plan_age_ns = in.plan_horizon_ns + 1;
  EXPECT_EQ(run.step(in), State::kForceHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kPlanStale);
}

TEST(Supervisor, AStalledPlannerIsToldApartAndFallsBackToTheForceHold) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  const auto timeout = config::time::secondsToNs(config::supervisor::kPlannerHeartbeatTimeout);
  in.planner_heartbeat_age_ns = timeout;
  EXPECT_EQ(run.step(in), State::kTrack);
  in.planner_heartbeat_age_ns = timeout + 1;
  in.plan_valid = false;  // the stall outranks what it causes
  EXPECT_EQ(run.step(in), State::kForceHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kPlannerStalled);
  EXPECT_NEAR(run.drain().back().value, config::supervisor::kPlannerHeartbeatTimeout, 1e-8);
}

TEST(Supervisor, TheForceHoldEndsEarlyOnALostContactOrAStop) {
  for (const bool stop : {false, true}) {
    Rig run;
    ASSERT_TRUE(run.driveTo(State::kForceHold));
    SupervisorInput in = sitting(State::kForceHold);
    if (stop) {
      in.stop_requested = true;
    } else {
      in.normal_force = 0.0;
    }
    State s = State::kForceHold;
    int cycles = 0;
    while (s == State::kForceHold && cycles < 1000) {
      s = run.step(in);
      ++cycles;
    }
    EXPECT_EQ(s, State::kFaultRetract);
    EXPECT_EQ(run.sup.lastCause(), stop ? Cause::kStopRequested : Cause::kContactLost);
    EXPECT_LT(cycles, stop ? 2 : 150);
    EXPECT_EQ(run.sup.faultCause(), Cause::kPlanMissing);
  }
}

TEST(Supervisor, APlanThatEndsWithTheTaskDoesNotFaultItsCompletion) {
  // The offline modes' plan covers the task exactly; a skipped robot period can take the task
  // time past the end of both in one step. Completion wins; a broken plan still faults.
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.plan_age_ns = in.plan_horizon_ns + 2 * kMs;
  in.task_complete = true;
  EXPECT_EQ(run.step(in), State::kRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kTaskComplete);
  EXPECT_FALSE(run.sup.faulted());

  Rig broken;
  ASSERT_TRUE(broken.driveTo(State::kTrack));
  in.plan_finite = false;
  EXPECT_EQ(broken.step(in), State::kForceHold);
  EXPECT_EQ(broken.sup.lastCause(), Cause::kPlanNonFinite);
}

TEST(Supervisor, PlanAgeFractionComesFromTheLimits) {
  SupervisorLimits limits = SupervisorLimits::fromConfig();
  limits.plan_age_fraction = 0.5;
  Rig run(limits);
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.plan_fixed = true;  // no maximum age: the fraction alone
  in.plan_age_ns = 500 * kMs;
  EXPECT_EQ(run.step(in), State::kTrack);
  in.plan_age_ns = 600 * kMs;
  EXPECT_EQ(run.step(in), State::kForceHold);
  EXPECT_NEAR(run.drain().back().value, 0.6, 1e-12);
}

TEST(Supervisor, ForceLimitComesFromTheLimits) {
  SupervisorLimits limits = SupervisorLimits::fromConfig();
  limits.force_limit = 5.0;
  Rig run(limits);
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.normal_force = in.settle_force = 5.0;
  EXPECT_EQ(run.step(in), State::kTrack);
  in.normal_force = in.settle_force = 5.01;
  EXPECT_EQ(run.step(in), State::kFaultRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kForceLimit);
}

// ----------------------------------------------------------------------------------------------
// Stop requests.
// ----------------------------------------------------------------------------------------------

TEST(Supervisor, StopWhileWaitingEndsTheRunWithoutMoving) {
  Rig run;
  SupervisorInput in = sitting(State::kWaitSession);
  in.stop_requested = true;
  EXPECT_EQ(run.step(in), State::kDone);
  EXPECT_EQ(run.sup.lastCause(), Cause::kStopRequested);
  EXPECT_FALSE(run.sup.faulted());
}

TEST(Supervisor, StopWhileApproachingHoldsWithoutAFault) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kApproach));
  SupervisorInput in = sitting(State::kApproach);
  in.stop_requested = true;
  in.approach_reached = true;  // the stop wins over progress
  EXPECT_EQ(run.step(in), State::kHold);
  EXPECT_EQ(run.sup.lastCause(), Cause::kStopRequested);
  EXPECT_FALSE(run.sup.faulted());
}

TEST(Supervisor, StopInContactRetractsToDone) {
  for (State s : {State::kDescend, State::kSettle, State::kTrack}) {
    Rig run;
    ASSERT_TRUE(run.driveTo(s));
    SupervisorInput in = sitting(s);
    in.stop_requested = true;
    EXPECT_EQ(run.step(in), State::kRetract) << toString(s);
    EXPECT_EQ(run.sup.lastCause(), Cause::kStopRequested);
    in = sitting(State::kRetract);
    in.retract_reached = true;
    EXPECT_EQ(run.step(in), State::kDone) << toString(s);
    EXPECT_FALSE(run.sup.faulted());
  }
}

TEST(Supervisor, AFaultOutranksAStopRequest) {
  Rig run;
  ASSERT_TRUE(run.driveTo(State::kTrack));
  SupervisorInput in = sitting(State::kTrack);
  in.stop_requested = true;
  in.normal_force = in.settle_force = 15.0;
  EXPECT_EQ(run.step(in), State::kFaultRetract);
  EXPECT_EQ(run.sup.lastCause(), Cause::kForceLimit);
}

// ----------------------------------------------------------------------------------------------
// The log, the names, the limits and the heap.
// ----------------------------------------------------------------------------------------------

TEST(TransitionLog, CountsWhatItCannotHoldAndKeepsTheOldest) {
  TransitionLog<2> log;
  for (int i = 0; i < 3; ++i) log.push({.t_ns = i, .cause = Cause::kContact});
  EXPECT_EQ(log.size(), 2U);
  EXPECT_EQ(log.total(), 3U);
  EXPECT_EQ(log.dropped(), 1U);
  Transition tr;
  ASSERT_TRUE(log.pop(tr));
  EXPECT_EQ(tr.t_ns, 0);
  log.push({.t_ns = 3});  // room again, after the wrap
  ASSERT_TRUE(log.pop(tr));
  EXPECT_EQ(tr.t_ns, 1);
  ASSERT_TRUE(log.pop(tr));
  EXPECT_EQ(tr.t_ns, 3);
  EXPECT_FALSE(log.pop(tr));
  EXPECT_EQ(log.dropped(), 1U);
  EXPECT_EQ(log.total(), 4U);
}

TEST(Supervisor, StepDoesNotAllocate) {
  Rig nominal;
  Rig faulty;
  SupervisorInput spike = sitting(State::kTrack);
  spike.normal_force = 12.0;
  Transition tr;
  const std::uint64_t allocations = test_support::allocationsDuring([&] {
    (void)nominal.driveTo(State::kDone);
    (void)faulty.driveTo(State::kTrack);
    (void)faulty.step(spike);
    (void)faulty.step(sitting(State::kFaultRetract));
    while (nominal.sup.popTransition(tr)) {
    }
  });
  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(nominal.sup.state(), State::kDone);
  EXPECT_EQ(faulty.sup.state(), State::kFaultRetract);
}

bool snakeCase(std::string_view name) {
  if (name.empty() || name.front() == '_' || name.back() == '_') return false;
  for (char c : name) {
    if (!((c >= 'a' && c <= 'z') || c == '_')) return false;
  }
  return true;
}

TEST(Supervisor, NamesAreDistinctSnakeCase) {
  std::set<std::string_view> names;
  for (int i = 0; i <= static_cast<int>(State::kHold); ++i) {
    const std::string_view name = toString(static_cast<State>(i));
    EXPECT_TRUE(snakeCase(name)) << name;
    EXPECT_NE(name, "unknown");
    EXPECT_TRUE(names.insert(name).second) << name;
  }
  names.clear();
  for (int i = 0; i <= static_cast<int>(Cause::kFtDisagrees); ++i) {
    const std::string_view name = toString(static_cast<Cause>(i));
    EXPECT_TRUE(snakeCase(name)) << name;
    EXPECT_NE(name, "unknown");
    EXPECT_TRUE(names.insert(name).second) << name;
  }
  static_assert(std::string_view(toString(State::kFaultRetract)) == "fault_retract");
  static_assert(std::string_view(toString(Cause::kForceLimit)) == "force_limit");
  static_assert(std::string_view(toString(Cause::kSessionReady)) == "session_ready");
}

TEST(Supervisor, OnlyFaultCausesAreFaults) {
  for (Cause c : {Cause::kNone, Cause::kStarted, Cause::kSessionReady, Cause::kApproachReached,
                  Cause::kContact, Cause::kForceSettled, Cause::kTaskComplete, Cause::kRetracted,
                  Cause::kStopRequested, Cause::kForceHoldTimeout}) {
    EXPECT_FALSE(isFault(c)) << toString(c);
  }
  for (int i = static_cast<int>(Cause::kSessionLost); i <= static_cast<int>(Cause::kFtDisagrees);
       ++i) {
    EXPECT_TRUE(isFault(static_cast<Cause>(i))) << toString(static_cast<Cause>(i));
  }
}

TEST(SupervisorLimits, ConfigIsValidAndOrderingsAreChecked) {
  const SupervisorLimits config = SupervisorLimits::fromConfig();
  EXPECT_TRUE(config.valid());
  EXPECT_EQ(config.min_quality, ConnectionQuality::kGood);
  SupervisorLimits bad = config;
  bad.contact_force = bad.force_limit;
  EXPECT_FALSE(bad.valid());
  bad = config;
  bad.contact_lost_force = bad.contact_force;
  EXPECT_FALSE(bad.valid());
  bad = config;
  bad.settle_hold_ns = bad.settle_timeout_ns;
  EXPECT_FALSE(bad.valid());
  bad = config;
  bad.min_tip_height = bad.max_tip_height;
  EXPECT_FALSE(bad.valid());
  bad = config;
  bad.joint_margin = kNaN;
  EXPECT_FALSE(bad.valid());
}

}  // namespace
