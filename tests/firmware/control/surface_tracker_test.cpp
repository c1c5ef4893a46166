// The surface observer against synthetic contacts whose truth is known in closed form: the
// force of each sample is the Hertz law written out here (F = 4/3 E* sqrt(R) d^1.5 of the true
// indentation), the surface a sine or a ramp, the tip still or moving on its own. Checked: the
// sine is followed in position, velocity and acceleration as the observer's error transfer
// p^3 / (p + w)^3 predicts; the estimate does not move with the tip; the sensor noise is cut;
// it starts with the velocity of the light touch before it; out of contact it coasts after a
// falling surface, never above the tip, and stops after its
// coast time; non-finite input is rejected and counted; a gap restarts it; a measurement far
// from the prediction (an F/T spike with the tool lifted) is gated, and one that persists
// restarts it; no heap.

#include "firmware/control/surface_tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <random>

#include "tests/support/no_alloc.hpp"

namespace {

using firmware::control::SurfaceStatus;
using firmware::control::SurfaceTracker;
using firmware::control::SurfaceTrackerParams;

constexpr std::int64_t kUs = 1'000;
constexpr std::int64_t kPeriodNs = 1'000 * kUs;  // 1 kHz, as the control loop
constexpr double kDt = 1e-3;
constexpr double kPi = std::numbers::pi;
constexpr double kEStar = 50e3 / (1.0 - 0.49 * 0.49);  // [Pa] scenario values, apart from config
constexpr double kR = 0.01;                            // [m]
constexpr double kBandwidth = 8.0;                     // [Hz]
constexpr double kMinForce = 0.5;                      // [N]
constexpr double kLostForce = 0.1;                     // [N]
constexpr double kMaxSpeed = 0.05;                     // [m/s]
constexpr double kMaxCoast = 0.3;                      // [s]
constexpr double kPulseAmplitude = 0.003;              // [m] the paper's pulsation
constexpr double kPulseFrequency = 1.0;                // [Hz]
constexpr double kPressDepth = 0.0045;                 // [m] about 3 N on this pad

SurfaceTrackerParams params() {
  SurfaceTrackerParams p;
  p.bandwidth_hz = kBandwidth;
  p.min_force = kMinForce;
  p.lost_force = kLostForce;
  p.max_speed = kMaxSpeed;
  p.max_coast_s = kMaxCoast;
  p.max_gap_s = 0.01;
  p.innovation_gate = 0.002;
  p.gate_hold_s = 0.05;
  p.E_star = kEStar;
  p.R = kR;
  return p;
}

/// The Hertz force of a true indentation d (0 out of contact).
double hertzForce(double d) {
  return d > 0 ? 4.0 / 3.0 * kEStar * std::sqrt(kR) * std::pow(d, 1.5) : 0.0;
}

std::int64_t at(int k) { return static_cast<std::int64_t>(k) * kPeriodNs; }

TEST(SurfaceTracker, FollowsAPulsingPadInPositionVelocityAndAcceleration) {
  SurfaceTracker tracker(params());
  const double w = 2 * kPi * kPulseFrequency;
  // The observer's closed-loop transfers from the measurement z at p = j w (w_o its triple
  // pole): s/z = 1 - p^3 / (p + w_o)^3, v/(p z) = (w_o^3 + 3 w_o^2 p) / (p + w_o)^3,
  // a/(p^2 z) = w_o^3 / (p + w_o)^3; the relative error of each is |1 - that|.
  const double wo = 2 * kPi * kBandwidth;
  const std::complex<double> p(0.0, w), cube = (p + wo) * (p + wo) * (p + wo);
  const double error_s = std::abs(p * p * p / cube);
  const double error_v = std::abs(1.0 - (wo * wo * wo + 3 * wo * wo * p) / cube);
  const double error_a = std::abs(1.0 - wo * wo * wo / cube);
  double worst_s = 0, worst_v = 0, worst_a = 0;
  for (int k = 0; k < 4000; ++k) {
    const double t = k * kDt;
    const double s = kPulseAmplitude * std::sin(w * t);
    const double tip = s - kPressDepth;  // the tool rides the pad at a constant indentation
    (void)tracker.update(at(k), tip, hertzForce(s - tip), true);
    if (t < 2.0) continue;  // the start-up transient (from v = a = 0) has decayed
    worst_s = std::max(worst_s, std::abs(tracker.offset() - s));
    worst_v =
        std::max(worst_v, std::abs(tracker.velocity() - kPulseAmplitude * w * std::cos(w * t)));
    worst_a = std::max(
        worst_a, std::abs(tracker.acceleration() + kPulseAmplitude * w * w * std::sin(w * t)));
  }
  EXPECT_TRUE(tracker.valid());
  EXPECT_TRUE(tracker.inContact());
  // As predicted (position 0.2 % of 3 mm = 6 um, velocity 4 %, acceleration 37 %: the
  // acceleration lags), with 20 % of margin for the Euler step.
  EXPECT_LT(worst_s, 1.2 * error_s * kPulseAmplitude) << "predicted " << error_s;
  EXPECT_GT(worst_s, 0.8 * error_s * kPulseAmplitude) << "predicted " << error_s;
  EXPECT_LT(worst_s, 10e-6);
  EXPECT_LT(worst_v, 1.2 * error_v * kPulseAmplitude * w) << "predicted " << error_v;
  EXPECT_LT(worst_a, 1.2 * error_a * kPulseAmplitude * w * w) << "predicted " << error_a;
}

TEST(SurfaceTracker, DoesNotMoveWithTheTipOnAStaticPad) {
  SurfaceTracker tracker(params());
  double worst = 0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * kDt;
    // The tool presses in and out by +-1.5 mm at 3 Hz (a force loop at work): the indentation
    // changes, the surface does not.
    const double tip = -kPressDepth + 0.0015 * std::sin(2 * kPi * 3.0 * t);
    ASSERT_NE(tracker.update(at(k), tip, hertzForce(-tip), true), SurfaceStatus::kNonFinite);
    worst = std::max(worst, std::abs(tracker.offset()));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(std::abs(tracker.velocity()), 1e-6);
}

TEST(SurfaceTracker, CutsTheSensorNoise) {
  SurfaceTracker tracker(params());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.02);  // [N] the F/T's at 1 kHz
  const double F = hertzForce(kPressDepth);
  // The raw measurement's scatter: dd/dF * sigma.
  const double raw_sigma = 0.02 * kPressDepth / (1.5 * F);
  double sum2 = 0;
  int n = 0;
  for (int k = 0; k < 4000; ++k) {
    (void)tracker.update(at(k), -kPressDepth, F + noise(rng), true);
    if (k < 1000) continue;
    sum2 += tracker.offset() * tracker.offset();
    ++n;
  }
  const double sigma = std::sqrt(sum2 / n);
  EXPECT_LT(sigma, 0.5 * raw_sigma) << "raw " << raw_sigma;
}

TEST(SurfaceTracker, CoastsAfterAFallingSurfaceNeverAboveTheTipThenStops) {
  SurfaceTracker tracker(params());
  constexpr double kFallSpeed = 0.01;  // [m/s]
  constexpr double kTip = -0.002;      // [m] the tool stays here
  int k = 0;
  // Static contact first, then the pad falls away under the still tool.
  for (; k < 1000; ++k) (void)tracker.update(at(k), kTip, hertzForce(0.0 - kTip), true);
  bool lost = false;
  double lost_at = 0;  // [m] the estimate when the contact was lost
  std::int64_t lost_ns = 0;
  for (; k < 2000; ++k) {
    const double t = (k - 1000) * kDt;
    const double s = -kFallSpeed * t;
    const double force = hertzForce(s - kTip);
    const SurfaceStatus status = tracker.update(at(k), kTip, force, true);
    if (status == SurfaceStatus::kCoasting && !lost) {
      lost = true;
      lost_at = tracker.offset();
      lost_ns = at(k);
    }
    if (status == SurfaceStatus::kCoasting && force < kLostForce) {
      EXPECT_LE(tracker.offset(), kTip) << "at " << t;
    }
    if (lost && at(k) - lost_ns < static_cast<std::int64_t>(kMaxCoast * 1e9) - kPeriodNs) {
      // Coasting: still falling with the pad, at about its speed (the contact is lost 0.15 s
      // into the fall, while the observer's response to the ramp still overshoots by ~25 %).
      EXPECT_NEAR(tracker.velocity(), -kFallSpeed, 0.35 * kFallSpeed) << "at " << t;
      EXPECT_LT(tracker.velocity(), 0.0);
      EXPECT_FALSE(tracker.inContact());
    }
  }
  ASSERT_TRUE(lost);
  // Led after the pad (not left at the contact height), then stopped after the coast time.
  EXPECT_LT(tracker.offset(), lost_at - 0.5 * kFallSpeed * kMaxCoast);
  EXPECT_EQ(tracker.velocity(), 0.0);
  const double stopped = tracker.offset();
  (void)tracker.update(at(k++), kTip, 0.0, true);
  EXPECT_EQ(tracker.offset(), stopped);
}

// A light touch below the measuring threshold is still a contact: the estimate is predicted,
// not pulled down to the tip (which is indented under the surface).
TEST(SurfaceTracker, ALightTouchBetweenTheThresholdsKeepsTheEstimate) {
  SurfaceTracker tracker(params());
  int k = 0;
  for (; k < 500; ++k) (void)tracker.update(at(k), -kPressDepth, hertzForce(kPressDepth), true);
  // 0.3 N: between lost_force and min_force, the tip 0.8 mm under the surface, for 1 s.
  const double light = 0.3;
  const double depth = std::pow(light / (4.0 / 3.0 * kEStar * std::sqrt(kR)), 2.0 / 3.0);
  for (int i = 0; i < 1000; ++i, ++k) {
    EXPECT_EQ(tracker.update(at(k), -depth, light, true), SurfaceStatus::kCoasting);
  }
  EXPECT_NEAR(tracker.offset(), 0.0, 1e-5) << "the surface stays where it was";
  EXPECT_GT(tracker.offset(), -depth + 1e-4) << "not pulled down to the tip";
}

TEST(SurfaceTracker, AnEstimateAboveALiftedTipIsBroughtDownToIt) {
  SurfaceTracker tracker(params());
  int k = 0;
  for (; k < 500; ++k) (void)tracker.update(at(k), -kPressDepth, hertzForce(kPressDepth), true);
  // The tool is lifted 5 mm above the pad: no force; the surface cannot be above the tip.
  const double lifted = -0.005;
  (void)tracker.update(at(k++), lifted, 0.0, true);
  EXPECT_LE(tracker.offset(), lifted);
  EXPECT_LE(tracker.velocity(), 0.0);
}

TEST(SurfaceTracker, NoEstimateBeforeContactRejectsNonFiniteAndRestartsAfterAGap) {
  SurfaceTracker tracker(params());
  EXPECT_EQ(tracker.update(at(0), 0.01, 0.0, true), SurfaceStatus::kNone);
  EXPECT_FALSE(tracker.valid());
  EXPECT_EQ(tracker.update(at(1), -kPressDepth, hertzForce(kPressDepth), true),
            SurfaceStatus::kStarted);
  EXPECT_NEAR(tracker.offset(), 0.0, 1e-12);
  EXPECT_EQ(tracker.update(at(2), -kPressDepth, hertzForce(kPressDepth), true),
            SurfaceStatus::kTracking);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(tracker.update(at(3), kNaN, 3.0, true), SurfaceStatus::kNonFinite);
  EXPECT_EQ(tracker.update(at(3), -kPressDepth, kNaN, true), SurfaceStatus::kNonFinite);
  EXPECT_EQ(tracker.update(at(3), -kPressDepth, std::numeric_limits<double>::infinity(), true),
            SurfaceStatus::kNonFinite);
  EXPECT_EQ(tracker.nonFiniteInputs(), 3U);
  EXPECT_TRUE(std::isfinite(tracker.offset()));
  // No new force sample: predicted only.
  EXPECT_EQ(tracker.update(at(3), -kPressDepth, kNaN, false), SurfaceStatus::kCoasting);
  // 50 ms without a sample (beyond max_gap): the estimate restarts from the next measurement.
  EXPECT_EQ(tracker.update(at(53), -kPressDepth - 0.001, hertzForce(kPressDepth), true),
            SurfaceStatus::kStarted);
  EXPECT_NEAR(tracker.offset(), -0.001, 1e-12);
  EXPECT_EQ(tracker.velocity(), 0.0);
  tracker.reset();
  EXPECT_FALSE(tracker.valid());
}

TEST(SurfaceTracker, SpikesWithTheToolLiftingOffAreGatedNotFollowed) {
  // What a loaded machine showed: the tool lifting off the pad (here 40 mm/s), and spikes of the
  // F/T from the arm's acceleration (1.5 N, 3 samples every 20 ms) read as contacts at the tip.
  SurfaceTracker tracker(params());
  int k = 0;
  for (; k < 500; ++k) (void)tracker.update(at(k), -kPressDepth, hertzForce(kPressDepth), true);
  double tip = -kPressDepth;
  double highest = tracker.offset();
  for (int i = 0; i < 400; ++i, ++k) {
    tip += 0.04 * kDt;
    const bool spike = tip > 0.003 && i % 20 < 3;
    const double force = tip < 0.0 ? hertzForce(-tip) : (spike ? 1.5 : 0.0);
    const SurfaceStatus s = tracker.update(at(k), tip, force, true);
    if (spike) {
      EXPECT_EQ(s, SurfaceStatus::kGated) << i;
    }
    highest = std::max(highest, tracker.offset());
  }
  EXPECT_LT(highest, 1e-4) << "the estimate stays at the pad, not led up by the tip";
  EXPECT_EQ(tracker.gatedMeasurements(), 30U) << "every spike: 10 bursts of 3";
  EXPECT_EQ(tracker.gateRestarts(), 0U);
}

TEST(SurfaceTracker, AMeasurementThatStaysOffTheGateRestartsTheEstimate) {
  // The pad raised 4 mm under the tool at once (a step, beyond the gate): refused for the
  // gate's hold, then the estimate restarts from the measurements.
  SurfaceTracker tracker(params());
  int k = 0;
  for (; k < 500; ++k) (void)tracker.update(at(k), -kPressDepth, hertzForce(kPressDepth), true);
  const double raised = 0.004;
  int gated = 0;
  for (; gated < 1000; ++gated, ++k) {
    const SurfaceStatus s =
        tracker.update(at(k), raised - kPressDepth, hertzForce(kPressDepth), true);
    if (s != SurfaceStatus::kGated) {
      EXPECT_EQ(s, SurfaceStatus::kStarted);
      break;
    }
  }
  EXPECT_EQ(gated, 50) << "gate_hold_s at 1 kHz";
  EXPECT_NEAR(tracker.offset(), raised, 1e-12);
  EXPECT_EQ(tracker.gateRestarts(), 1U);
  EXPECT_EQ(tracker.gatedMeasurements(), 51U);
  // A measurement in the gate ends a run of gated ones: the next run counts its hold anew.
  EXPECT_EQ(tracker.update(at(k + 1), raised - kPressDepth, hertzForce(kPressDepth), true),
            SurfaceStatus::kTracking);
}

// A pad rising fast under a still tip (5 mm at 1.5 Hz rises at 47 mm/s): the force passes the
// light touch (lost_force to min_force) in a few samples, and the estimate starts with the
// velocity of the surface heights read there, not at rest (a triple pole started at rest
// overshot the crest by 0.6 mm in the closed loop). Truth: the ramp's own speed.
TEST(SurfaceTracker, StartsWithTheVelocityOfTheLightTouch) {
  for (const double speed : {0.047, 0.02, -0.01}) {
    SurfaceTracker tracker(params());
    // The tip still at 0, the surface at speed * t - 0.2 mm: it touches at k = 0.2 mm / speed;
    // a falling surface (speed < 0) starts pressed and draws away, then is met by the tip
    // moving down faster.
    const double tip_speed = speed < 0 ? -0.03 : 0.0;
    int k = 0;
    SurfaceStatus status = SurfaceStatus::kNone;
    for (; k < 2000 && status != SurfaceStatus::kStarted; ++k) {
      const double t = k * kDt;
      const double surface = speed * t - 0.0002;
      const double tip = tip_speed * t;
      status = tracker.update(at(k), tip, hertzForce(surface - tip), true);
    }
    ASSERT_EQ(status, SurfaceStatus::kStarted) << speed;
    const double t = (k - 1) * kDt;
    EXPECT_NEAR(tracker.offset(), speed * t - 0.0002, 1e-9) << speed;
    EXPECT_NEAR(tracker.velocity(), speed, 0.02 * std::abs(speed)) << speed;
  }
}

// The slope needs a touch that lasts: a force that jumps past min_force in one sample (a touch
// spanning less than min_start_span_s) starts at rest, as does a touch broken by a lift-off.
TEST(SurfaceTracker, AShortOrBrokenTouchStartsAtRest) {
  {
    SurfaceTracker tracker(params());
    EXPECT_EQ(tracker.update(at(0), 0.0, 0.3, true), SurfaceStatus::kNone);
    EXPECT_EQ(tracker.update(at(1), 0.0, 1.0, true), SurfaceStatus::kStarted);
    EXPECT_EQ(tracker.velocity(), 0.0) << "two samples 1 ms apart: under the span";
  }
  {
    SurfaceTracker tracker(params());
    int k = 0;
    // A light touch rising at 20 mm/s for 10 ms, then lifted off, then a jump into contact.
    for (; k < 10; ++k) (void)tracker.update(at(k), 0.0, hertzForce(0.0003 + 0.02 * k * kDt), true);
    EXPECT_EQ(tracker.update(at(k++), 0.0, 0.0, true), SurfaceStatus::kNone);
    EXPECT_EQ(tracker.update(at(k++), 0.0, 0.2, true), SurfaceStatus::kNone);
    EXPECT_EQ(tracker.update(at(k++), 0.0, 1.0, true), SurfaceStatus::kStarted);
    EXPECT_EQ(tracker.velocity(), 0.0) << "the lifted-off touch forgotten";
  }
  {
    // A steep touch whose slope is beyond the speed clamp starts at the clamp.
    SurfaceTracker tracker(params());
    int k = 0;
    SurfaceStatus status = SurfaceStatus::kNone;
    for (; k < 100 && status != SurfaceStatus::kStarted; ++k) {
      status = tracker.update(at(k), 0.0, hertzForce(0.2 * k * kDt - 0.0002), true);
    }
    ASSERT_EQ(status, SurfaceStatus::kStarted);
    EXPECT_EQ(tracker.velocity(), kMaxSpeed);
  }
}

TEST(SurfaceTracker, UpdateDoesNotAllocate) {
  SurfaceTracker tracker(params());
  int k = 0;
  const auto allocations = test_support::allocationsDuring([&] {
    for (; k < 200; ++k) {
      const double s = kPulseAmplitude * std::sin(2 * kPi * k * kDt);
      (void)tracker.update(at(k), -kPressDepth, hertzForce(s + kPressDepth), k % 2 == 0);
    }
  });
  EXPECT_EQ(allocations, 0U);
}

}  // namespace
