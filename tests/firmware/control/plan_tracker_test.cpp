// The plan tracker against hand-built plans whose knots say which plan they came from: the
// hand-over at the pending plan's start (and at once before tracking), the refusals counted by
// reason, the fixed (offline) plan, and no heap in the cycle's calls.

#include "firmware/control/plan_tracker.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <memory>

#include "tests/support/no_alloc.hpp"

namespace {

using firmware::control::MpcPlan;
using firmware::control::OfflinePlan;
using firmware::control::PlanOffer;
using firmware::control::PlanSampleStatus;
using firmware::control::PlanTracker;

constexpr std::int64_t kMs = 1'000'000;

/// A plan whose every knot's first joint holds `mark`, starting at start_ns [ns] (task time).
template <class P>
std::unique_ptr<P> markedPlan(std::uint64_t id, std::int64_t start_ns, double mark,
                              double surface_offset = 0.0) {
  auto p = std::make_unique<P>();
  p->id = id;
  p->start_ns = start_ns;
  p->knots = P::kKnots;
  p->surface_offset = surface_offset;
  for (auto& x : p->x) x.setConstant(mark);
  for (auto& u : p->u) u.setConstant(mark);
  return p;
}

double sampledMark(const PlanTracker& t) { return t.lastSample().x[0]; }

TEST(PlanTracker, HasNoPlanUntilOneIsOffered) {
  PlanTracker t;
  EXPECT_EQ(t.sample(0), PlanSampleStatus::kNoPlan);
  EXPECT_FALSE(t.usable());
  EXPECT_EQ(t.tracked().id, 0U);
  EXPECT_EQ(t.offer(nullptr), PlanOffer::kNone);
  EXPECT_EQ(t.counters().offered, 0U);
}

// The first plan of a task must be solved from the settled arm: requireStateFrom drops the
// plans held from older states and refuses such plans from then on (a late one from before).
TEST(PlanTracker, RequiringANewerStateDropsAndRefusesPlansFromOlderOnes) {
  PlanTracker t;
  auto old_plan = markedPlan<MpcPlan>(1, 0, 1.0, 0.003);
  old_plan->state_seq = 10;
  ASSERT_EQ(t.offer(old_plan.get()), PlanOffer::kPending);
  ASSERT_TRUE(t.handOver(0, false));
  auto older_pending = markedPlan<MpcPlan>(2, 0, 2.0);
  older_pending->state_seq = 11;
  ASSERT_EQ(t.offer(older_pending.get()), PlanOffer::kPending);
  ASSERT_NE(t.firstState(), nullptr);
  t.requireStateFrom(20);
  EXPECT_EQ(t.tracked().id, 0U);
  EXPECT_DOUBLE_EQ(t.tracked().surface_offset, 0.0);
  EXPECT_EQ(t.firstState(), nullptr);
  EXPECT_FALSE(t.handOver(0, false)) << "the pending plan from state 11 was dropped too";
  EXPECT_EQ(t.sample(0), PlanSampleStatus::kNoPlan);
  // A plan solved from state 19 that arrives late: refused and counted.
  auto late = markedPlan<MpcPlan>(3, 0, 3.0);
  late->state_seq = 19;
  EXPECT_EQ(t.offer(late.get()), PlanOffer::kOldState);
  EXPECT_EQ(t.counters().old_state, 1U);
  EXPECT_EQ(t.counters().rejected(), 1U);
  // The one from the settled state is taken, its first state is what the start check reads.
  auto first = markedPlan<MpcPlan>(4, 0, 4.0);
  first->state_seq = 20;
  EXPECT_EQ(t.offer(first.get()), PlanOffer::kPending);
  EXPECT_TRUE(t.handOver(0, false));
  EXPECT_EQ(t.tracked().state_seq, 20U);
  ASSERT_NE(t.firstState(), nullptr);
  EXPECT_EQ((*t.firstState())[0], 4.0);
  // Ids still only grow: plan 3, refused, does not come back as "newer" than nothing.
  EXPECT_EQ(t.offer(late.get()), PlanOffer::kNotNewer);
}

// A plan far in the future would wait as the pending one while the running plan ages out.
TEST(PlanTracker, WhileTrackingAPlanStartingTooFarAheadIsRefused) {
  PlanTracker t(100 * kMs);
  const auto near = markedPlan<MpcPlan>(1, 1100 * kMs, 1.0);
  EXPECT_EQ(t.offer(near.get(), 1000 * kMs, true), PlanOffer::kPending) << "100 ms ahead";
  const auto far = markedPlan<MpcPlan>(2, 1101 * kMs, 2.0);
  EXPECT_EQ(t.offer(far.get(), 1000 * kMs, true), PlanOffer::kTooEarly);
  EXPECT_EQ(t.counters().too_early, 1U);
  EXPECT_EQ(t.counters().rejected(), 1U);
  // Before tracking there is no "now" to be ahead of: the first plan is taken.
  PlanTracker before(100 * kMs);
  EXPECT_EQ(before.offer(far.get(), 0, false), PlanOffer::kPending);
}

// A plan that arrives long after its own start closes the loop on an old state: refused while
// tracking (the running plan kept, its age the supervisor's), taken before tracking.
TEST(PlanTracker, WhileTrackingAPlanThatStartedTooLongAgoIsRefused) {
  PlanTracker t(100 * kMs, 5 * kMs);
  const auto edge = markedPlan<MpcPlan>(1, 995 * kMs, 1.0);
  EXPECT_EQ(t.offer(edge.get(), 1000 * kMs, true), PlanOffer::kPending) << "5 ms late";
  const auto late = markedPlan<MpcPlan>(2, 994 * kMs, 2.0);
  EXPECT_EQ(t.offer(late.get(), 1000 * kMs, true), PlanOffer::kTooLate);
  EXPECT_EQ(t.counters().too_late, 1U);
  EXPECT_EQ(t.counters().rejected(), 1U);
  PlanTracker before(100 * kMs, 5 * kMs);
  EXPECT_EQ(before.offer(late.get(), 1000 * kMs, false), PlanOffer::kPending);
  // The default bound is the configured one.
  PlanTracker configured;
  const auto past = markedPlan<MpcPlan>(3, 0, 3.0);
  EXPECT_EQ(configured.offer(past.get(),
                             config::time::secondsToNs(config::control::kMaxPlanLateness), true),
            PlanOffer::kPending);
  const auto older = markedPlan<MpcPlan>(4, 0, 4.0);
  EXPECT_EQ(
      configured.offer(older.get(),
                       config::time::secondsToNs(config::control::kMaxPlanLateness) + 1, true),
      PlanOffer::kTooLate);
}

// A plan closes the loop through the state it was solved from: one solved from a state older
// than the bound when it arrives is refused while tracking, whatever its start (planned for a
// late arrival, it starts on time); a plan from no measured state (state_seq 0) is not checked.
TEST(PlanTracker, WhileTrackingAPlanSolvedFromTooOldAStateIsRefused) {
  PlanTracker t(100 * kMs, 10 * kMs, 19 * kMs);
  const auto edge = markedPlan<MpcPlan>(1, 1000 * kMs, 1.0);
  edge->state_seq = 7;
  edge->measured_ns = 981 * kMs;
  EXPECT_EQ(t.offer(edge.get(), 1000 * kMs, true), PlanOffer::kPending) << "19 ms old";
  const auto old = markedPlan<MpcPlan>(2, 1000 * kMs, 2.0);
  old->state_seq = 8;
  old->measured_ns = 980 * kMs;
  EXPECT_EQ(t.offer(old.get(), 1000 * kMs, true), PlanOffer::kFeedbackTooOld) << "20 ms old";
  EXPECT_EQ(t.counters().feedback_too_old, 1U);
  EXPECT_EQ(t.counters().rejected(), 1U);
  PlanTracker before(100 * kMs, 10 * kMs, 19 * kMs);
  EXPECT_EQ(before.offer(old.get(), 1000 * kMs, false), PlanOffer::kPending) << "not tracking";
  const auto unmeasured = markedPlan<MpcPlan>(3, 1000 * kMs, 3.0);
  EXPECT_EQ(t.offer(unmeasured.get(), 1000 * kMs, true), PlanOffer::kPending);
  // The default bound is the configured one.
  PlanTracker configured;
  const std::int64_t bound = config::time::secondsToNs(config::control::kMaxPlanFeedbackAge);
  const auto past = markedPlan<MpcPlan>(4, bound, 4.0);  // measured at 0, starting now
  past->state_seq = 9;
  EXPECT_EQ(configured.offer(past.get(), bound, true), PlanOffer::kPending);
  const auto older = markedPlan<MpcPlan>(5, bound + 1, 5.0);
  older->state_seq = 10;
  EXPECT_EQ(configured.offer(older.get(), bound + 1, true), PlanOffer::kFeedbackTooOld);
}

// The tracker measures when each newer plan solved from a measured state arrives, taken or
// refused (a planner whose plans are all late must learn of it): the delay the next is planned
// over (planner::mpc::ArrivalDelay's rule). The same plan again, an older one, one before
// tracking or from no measured state are not arrivals.
TEST(PlanTracker, MeasuresWhenEachNewerPlanArrivedTakenOrRefused) {
  PlanTracker t(100 * kMs, 5 * kMs, 19 * kMs);
  const std::int64_t margin = config::time::secondsToNs(config::mpc::kArrivalMargin);
  EXPECT_EQ(t.planDelayNs(), config::time::secondsToNs(config::mpc::kExpectedSolveTime));
  const auto unmeasured = markedPlan<MpcPlan>(1, 1000 * kMs, 1.0);
  EXPECT_EQ(t.offer(unmeasured.get(), 998 * kMs, true), PlanOffer::kPending);
  EXPECT_EQ(t.counters().arrivals.measured, 0U);
  const auto first = markedPlan<MpcPlan>(2, 1000 * kMs, 2.0);
  first->state_seq = 5;
  first->measured_ns = 994 * kMs;
  EXPECT_EQ(t.offer(first.get(), 998 * kMs, true), PlanOffer::kPending);
  EXPECT_EQ(t.planDelayNs(), 4 * kMs + margin);
  EXPECT_EQ(t.offer(first.get(), 1003 * kMs, true), PlanOffer::kNotNewer);
  EXPECT_EQ(t.counters().arrivals.measured, 1U) << "an offer again is not an arrival";
  const auto late = markedPlan<MpcPlan>(4, 1000 * kMs, 4.0);
  late->state_seq = 6;
  late->measured_ns = 995 * kMs;
  EXPECT_EQ(t.offer(late.get(), 1012 * kMs, true), PlanOffer::kTooLate);
  EXPECT_EQ(t.planDelayNs(), 17 * kMs + margin) << "refused, still measured";
  const auto older = markedPlan<MpcPlan>(3, 1020 * kMs, 3.0);
  older->state_seq = 7;
  older->measured_ns = 1000 * kMs;
  (void)t.offer(older.get(), 1030 * kMs, true);
  EXPECT_EQ(t.counters().arrivals.measured, 2U) << "an older plan is no arrival";
  PlanTracker before;
  (void)before.offer(first.get(), 998 * kMs, false);
  EXPECT_EQ(before.counters().arrivals.measured, 0U) << "not tracking: the first plan";
}

// Plans planned for a longer delay than the planner's period arrive before their start and
// wait; each was replaced by the next before its start came, so none was handed over and the
// running plan went stale (the soak, 3 of its first 4 runs). The waiting plan now runs when a
// newer one arrives behind it, counted as an early hand-over.
TEST(PlanTracker, AWaitingPlanIsHandedOverWhenANewerOneArrives) {
  PlanTracker t;
  std::uint64_t id = 0;
  std::int64_t worst_age = 0;
  for (std::int64_t now = 100 * kMs; now < 300 * kMs; now += kMs) {
    if (now % (5 * kMs) == 0) {  // a plan every 5 ms, starting 8 ms after it arrives
      ++id;
      const auto p = markedPlan<MpcPlan>(id, now + 8 * kMs, static_cast<double>(id));
      ASSERT_EQ(t.offer(p.get(), now, true), PlanOffer::kPending);
    }
    (void)t.handOver(now, true);
    if (now >= 120 * kMs) {
      ASSERT_GT(t.tracked().id, 0U);
      worst_age = std::max(worst_age, now - t.tracked().start_ns);
    }
  }
  EXPECT_GE(t.tracked().id, id - 1) << "the plans keep coming into use";
  EXPECT_LE(worst_age, 5 * kMs);
  EXPECT_GT(t.counters().early_handovers, 30U);
  // Not before tracking: there every plan is the first and takes over at once.
  PlanTracker before;
  const auto a = markedPlan<MpcPlan>(1, 500 * kMs, 1.0);
  const auto b = markedPlan<MpcPlan>(2, 500 * kMs, 2.0);
  (void)before.offer(a.get());
  (void)before.offer(b.get());
  EXPECT_EQ(before.counters().early_handovers, 0U);
}

TEST(PlanTracker, BeforeTrackingTheFirstPlanTakesOverAtOnce) {
  PlanTracker t;
  const auto p = markedPlan<MpcPlan>(1, 500 * kMs, 1.0, 0.002);
  EXPECT_EQ(t.offer(p.get()), PlanOffer::kPending);
  EXPECT_TRUE(t.handOver(0, /*tracking=*/false));
  EXPECT_EQ(t.tracked().id, 1U);
  EXPECT_EQ(t.tracked().start_ns, 500 * kMs);
  EXPECT_EQ(t.tracked().end_ns, p->endNs());
  EXPECT_DOUBLE_EQ(t.tracked().surface_offset, 0.002);
  EXPECT_TRUE(t.tracked().follow_surface);
  EXPECT_EQ(t.sample(0), PlanSampleStatus::kBeforeStart);
  EXPECT_TRUE(t.usable());  // knot 0 held until the plan starts
  EXPECT_DOUBLE_EQ(sampledMark(t), 1.0);
}

TEST(PlanTracker, WhileTrackingAPendingPlanWaitsForItsStart) {
  PlanTracker t;
  const auto first = markedPlan<MpcPlan>(1, 0, 1.0);
  ASSERT_EQ(t.offer(first.get()), PlanOffer::kPending);
  ASSERT_TRUE(t.handOver(0, true));
  const auto second = markedPlan<MpcPlan>(2, 30 * kMs, 2.0);
  ASSERT_EQ(t.offer(second.get()), PlanOffer::kPending);
  for (std::int64_t now = 10 * kMs; now < 30 * kMs; now += kMs) {
    EXPECT_FALSE(t.handOver(now, true)) << now;
    EXPECT_EQ(t.sample(now), PlanSampleStatus::kOk);
    EXPECT_DOUBLE_EQ(sampledMark(t), 1.0) << "the active plan until the pending one starts";
  }
  EXPECT_TRUE(t.handOver(30 * kMs, true));
  EXPECT_EQ(t.sample(30 * kMs), PlanSampleStatus::kOk);
  EXPECT_DOUBLE_EQ(sampledMark(t), 2.0);
  EXPECT_EQ(t.tracked().id, 2U);
  EXPECT_EQ(t.counters().handovers, 2U);
  EXPECT_FALSE(t.handOver(40 * kMs, true)) << "nothing pending";
}

TEST(PlanTracker, RefusesEmptyAndOlderPlansAndCountsThem) {
  PlanTracker t;
  const auto p3 = markedPlan<MpcPlan>(3, 0, 3.0);
  ASSERT_EQ(t.offer(p3.get()), PlanOffer::kPending);
  ASSERT_TRUE(t.handOver(0, true));
  const auto p2 = markedPlan<MpcPlan>(2, 0, 2.0);
  EXPECT_EQ(t.offer(p2.get()), PlanOffer::kNotNewer);
  EXPECT_EQ(t.offer(p3.get()), PlanOffer::kNotNewer);
  auto empty = markedPlan<MpcPlan>(0, 0, 9.0);
  EXPECT_EQ(t.offer(empty.get()), PlanOffer::kEmpty);
  auto no_knots = markedPlan<MpcPlan>(7, 0, 9.0);
  no_knots->knots = 0;
  EXPECT_EQ(t.offer(no_knots.get()), PlanOffer::kEmpty);
  // A pending plan raises the bar too: a plan between it and the active one is refused.
  const auto p5 = markedPlan<MpcPlan>(5, 100 * kMs, 5.0);
  EXPECT_EQ(t.offer(p5.get()), PlanOffer::kPending);
  const auto p4 = markedPlan<MpcPlan>(4, 0, 4.0);
  EXPECT_EQ(t.offer(p4.get()), PlanOffer::kNotNewer);
  EXPECT_EQ(t.sample(10 * kMs), PlanSampleStatus::kOk);
  EXPECT_DOUBLE_EQ(sampledMark(t), 3.0);
  const auto& c = t.counters();
  EXPECT_EQ(c.offered, 7U);
  EXPECT_EQ(c.accepted, 2U);
  EXPECT_EQ(c.not_newer, 3U);
  EXPECT_EQ(c.empty, 2U);
  EXPECT_EQ(c.rejected(), 5U);
}

TEST(PlanTracker, AnExpiredPlanIsHeldAtItsEndAndANonFiniteOneIsNotUsable) {
  PlanTracker t;
  auto p = markedPlan<MpcPlan>(1, 0, 1.0);
  p->x.back().setConstant(4.0);
  ASSERT_EQ(t.offer(p.get()), PlanOffer::kPending);
  ASSERT_TRUE(t.handOver(0, true));
  EXPECT_EQ(t.sample(p->endNs() + kMs), PlanSampleStatus::kExpired);
  EXPECT_TRUE(t.usable());
  EXPECT_DOUBLE_EQ(sampledMark(t), 4.0);
  auto bad = markedPlan<MpcPlan>(2, 0, 1.0);
  bad->x[3].setConstant(std::numeric_limits<double>::quiet_NaN());
  ASSERT_EQ(t.offer(bad.get()), PlanOffer::kPending);
  ASSERT_TRUE(t.handOver(0, true));
  EXPECT_EQ(t.sample(3 * bad->dt_ns), PlanSampleStatus::kNonFinite);
  EXPECT_FALSE(t.usable());
  t.clearSample();
  EXPECT_EQ(t.status(), PlanSampleStatus::kNoPlan);
}

TEST(PlanTracker, AFixedPlanIsTrackedAndOfferedPlansAreRefused) {
  PlanTracker t;
  const auto whole = markedPlan<OfflinePlan>(1, 0, 7.0);
  t.trackFixed(whole.get());
  EXPECT_EQ(t.tracked().id, 1U);
  EXPECT_EQ(t.tracked().end_ns, whole->endNs());
  EXPECT_FALSE(t.tracked().follow_surface) << "the offline modes are the paper's open loop";
  const auto mpc = markedPlan<MpcPlan>(5, 0, 5.0);
  EXPECT_EQ(t.offer(mpc.get()), PlanOffer::kFixedTracked);
  EXPECT_FALSE(t.handOver(0, true));
  EXPECT_EQ(t.sample(whole->endNs() / 2), PlanSampleStatus::kOk);
  EXPECT_DOUBLE_EQ(sampledMark(t), 7.0);
  EXPECT_EQ(t.counters().refused_fixed, 1U);
  EXPECT_EQ(t.counters().rejected(), 1U);
}

TEST(PlanTracker, OfferHandOverAndSampleDoNotAllocate) {
  PlanTracker t;
  const auto a = markedPlan<MpcPlan>(1, 0, 1.0);
  const auto b = markedPlan<MpcPlan>(2, 20 * kMs, 2.0);
  const std::uint64_t allocations = test_support::allocationsDuring([&] {
    for (std::int64_t now = 0; now < 100 * kMs; now += kMs) {
      (void)t.offer(now == 0 ? a.get() : (now == 10 * kMs ? b.get() : nullptr));
      (void)t.handOver(now, true);
      (void)t.sample(now);
    }
  });
  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(t.tracked().id, 2U);
}

}  // namespace
