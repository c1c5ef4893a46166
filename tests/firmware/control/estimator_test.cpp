// The estimators against closed forms: the exact first-order step response at the sample
// times (also with jittered periods), a ramp's slope, the resets, the rejection of NaN, and the
// tare removing the tool's weight at several orientations from synthetic sensor readings.

#include "firmware/control/estimator.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>

#include "config/robot.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using firmware::control::ForceEstimateStatus;
using firmware::control::ForceEstimator;
using firmware::control::JointEstimateStatus;
using firmware::control::JointEstimator;
using firmware::control::TareCheck;
using planner::model::kNq;
using planner::model::Mat3;
using planner::model::Vec3;
using planner::model::VecQ;

constexpr std::int64_t kMs = 1'000'000;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kVelocityCutoff = 50.0;  // [Hz] scenario values, apart from config
constexpr double kForceCutoff = 20.0;     // [Hz]
constexpr double kMaxGap = 0.01;          // [s]
constexpr int kTareSamples = 8;
constexpr double kToolMass = 0.2;  // [kg]

/// 1 - exp(-2 pi fc t): the continuous first-order step response.
double stepResponse(double cutoff_hz, double t) {
  return 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * t);
}

/// [s] of a time in ns.
double seconds(std::int64_t t_ns) { return 1e-9 * static_cast<double>(t_ns); }

VecQ ramp(const VecQ& q0, const VecQ& slope, double t) { return q0 + t * slope; }

VecQ testQ() {
  VecQ q;
  for (int i = 0; i < kNq; ++i) q[i] = 0.3 * i - 0.9;
  return q;
}

VecQ testSlope() {
  VecQ v;
  for (int i = 0; i < kNq; ++i) v[i] = 0.25 * (i + 1) * (i % 2 == 0 ? 1.0 : -1.0);
  return v;
}

// --- JointEstimator ---------------------------------------------------------------------------

TEST(JointEstimator, FirstSampleResetsWithZeroVelocity) {
  JointEstimator est(kVelocityCutoff, kMaxGap);
  EXPECT_FALSE(est.valid());
  EXPECT_EQ(est.update(5 * kMs, testQ()), JointEstimateStatus::kReset);
  EXPECT_TRUE(est.valid());
  EXPECT_EQ(est.q(), testQ());
  EXPECT_TRUE(est.qd().isZero());
  EXPECT_EQ(est.timeNs(), 5 * kMs);
}

TEST(JointEstimator, RampGivesItsSlopeOnceTheFilterSettles) {
  JointEstimator est(kVelocityCutoff, kMaxGap);
  const VecQ q0 = testQ();
  const VecQ v = testSlope();
  // 0.3 s = 94 time constants at 50 Hz.
  for (int k = 0; k <= 300; ++k) {
    const double t = 1e-3 * k;
    (void)est.update(k * kMs, ramp(q0, v, t));
  }
  EXPECT_LT((est.qd() - v).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(JointEstimator, VelocityStepFollowsTheExactFirstOrderResponseAtEachSample) {
  JointEstimator est(kVelocityCutoff, kMaxGap);
  const VecQ q0 = testQ();
  const VecQ v = testSlope();
  const std::int64_t t0 = 40 * kMs;
  ASSERT_EQ(est.update(t0, q0), JointEstimateStatus::kReset);
  // From t0 the joints ramp: the backward difference is a velocity step at t0. The periods
  // jitter (0.6 to 1.4 ms): the exact discretisation still lands on the continuous response.
  const std::int64_t jitter[] = {600'000, 1'400'000, 1'000'000, 800'000, 1'200'000};
  std::int64_t t = t0;
  for (int k = 0; k < 40; ++k) {
    t += jitter[k % 5];
    const double elapsed = seconds(t - t0);
    ASSERT_EQ(est.update(t, ramp(q0, v, elapsed)), JointEstimateStatus::kOk);
    const VecQ expected = stepResponse(kVelocityCutoff, elapsed) * v;
    EXPECT_LT((est.qd() - expected).cwiseAbs().maxCoeff(), 1e-11) << "sample " << k;
  }
}

TEST(JointEstimator, AStepNoJointCanMakeIsRefusedUnlessItPersists) {
  // Speed limits 2 rad/s, factor 2: at most 4 mrad in 1 ms, 8 mrad in 2 ms.
  const VecQ qd_max = VecQ::Constant(2.0);
  JointEstimator est(kVelocityCutoff, kMaxGap, qd_max, 2.0, 3);
  const VecQ q0 = testQ();
  ASSERT_EQ(est.update(0, q0), JointEstimateStatus::kReset);
  VecQ q = q0;
  q[3] += 0.0039;  // at the limit: the arm at twice its speed limit, still a measurement
  EXPECT_EQ(est.update(kMs, q), JointEstimateStatus::kOk);
  // A flipped bit: joint 5 one radian off, for one message.
  VecQ flipped = q;
  flipped[4] += 1.0;
  EXPECT_EQ(est.update(2 * kMs, flipped), JointEstimateStatus::kImplausible);
  EXPECT_EQ(est.q(), q) << "the previous measurement kept";
  EXPECT_EQ(est.timeNs(), kMs) << "and its time: the next step is judged over both periods";
  // The next is plausible over the 2 ms since the kept one (7 mrad < 8 mrad).
  VecQ next = q;
  next[3] += 0.007;
  EXPECT_EQ(est.update(3 * kMs, next), JointEstimateStatus::kOk);
  EXPECT_EQ(est.q(), next);
  // A jump that persists: refused 3 times, then the arm is there (a reset, velocity 0).
  VecQ moved = next;
  moved[0] -= 0.5;
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(est.update((4 + k) * kMs, moved), JointEstimateStatus::kImplausible) << k;
  }
  EXPECT_EQ(est.update(7 * kMs, moved), JointEstimateStatus::kReset);
  EXPECT_EQ(est.q(), moved);
  EXPECT_TRUE(est.qd().isZero());
  // Without the check (the 2-argument constructor) any finite step is taken.
  JointEstimator unchecked(kVelocityCutoff, kMaxGap);
  ASSERT_EQ(unchecked.update(0, q0), JointEstimateStatus::kReset);
  EXPECT_EQ(unchecked.update(kMs, flipped), JointEstimateStatus::kOk);
}

TEST(JointEstimator, GapOrTimeNotIncreasingResets) {
  JointEstimator est(kVelocityCutoff, kMaxGap);
  const VecQ q0 = testQ();
  const VecQ v = testSlope();
  std::int64_t t = 0;
  for (int k = 0; k < 50; ++k, t += kMs) (void)est.update(t, ramp(q0, v, seconds(t)));
  t -= kMs;
  ASSERT_FALSE(est.qd().isZero());

  // A gap of exactly the maximum continues ...
  t += 10 * kMs;
  EXPECT_EQ(est.update(t, ramp(q0, v, seconds(t))), JointEstimateStatus::kOk);
  EXPECT_FALSE(est.qd().isZero());
  // ... one beyond it resets.
  t += 10 * kMs + 1;
  EXPECT_EQ(est.update(t, ramp(q0, v, seconds(t))), JointEstimateStatus::kReset);
  EXPECT_TRUE(est.qd().isZero());
  EXPECT_EQ(est.update(t + kMs, ramp(q0, v, seconds(t + kMs))), JointEstimateStatus::kOk);
  // The same time again, or an earlier one, resets.
  EXPECT_EQ(est.update(t + kMs, q0), JointEstimateStatus::kReset);
  EXPECT_EQ(est.update(t, q0), JointEstimateStatus::kReset);
  EXPECT_EQ(est.q(), q0);
  // reset() forgets the history.
  EXPECT_EQ(est.update(t + kMs, q0), JointEstimateStatus::kOk);
  est.reset();
  EXPECT_EQ(est.update(t + 2 * kMs, q0), JointEstimateStatus::kReset);
}

TEST(JointEstimator, NonFiniteSampleIsRejectedAndTheEstimateKept) {
  JointEstimator est(kVelocityCutoff, kMaxGap);
  const VecQ q0 = testQ();
  const VecQ v = testSlope();
  EXPECT_EQ(est.update(0, q0), JointEstimateStatus::kReset);
  EXPECT_EQ(est.update(kMs, ramp(q0, v, 1e-3)), JointEstimateStatus::kOk);
  const VecQ q_before = est.q();
  const VecQ qd_before = est.qd();
  VecQ bad = ramp(q0, v, 2e-3);
  bad[3] = kNaN;
  EXPECT_EQ(est.update(2 * kMs, bad), JointEstimateStatus::kNonFinite);
  bad[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(est.update(2 * kMs, bad), JointEstimateStatus::kNonFinite);
  EXPECT_EQ(est.q(), q_before);
  EXPECT_EQ(est.qd(), qd_before);
  EXPECT_EQ(est.timeNs(), kMs);
  // The next finite sample differences against the last accepted one (2 ms back).
  EXPECT_EQ(est.update(3 * kMs, ramp(q0, v, 3e-3)), JointEstimateStatus::kOk);
  const VecQ expected = stepResponse(kVelocityCutoff, 3e-3) * v;
  EXPECT_LT((est.qd() - expected).cwiseAbs().maxCoeff(), 1e-11);
}

/// config::robot's joint speed limits [rad/s].
VecQ configSpeedLimits() {
  VecQ v;
  for (int i = 0; i < v.size(); ++i) {
    v[i] = config::robot::kLinks[static_cast<std::size_t>(i)].qd_max;
  }
  return v;
}

TEST(JointEstimator, DefaultsComeFromTheConfig) {
  JointEstimator from_config(configSpeedLimits());
  JointEstimator explicit_params(config::control::kVelocityCutoff, config::control::kMaxGap);
  const VecQ q0 = testQ();
  const VecQ v = testSlope();
  for (int k = 0; k < 5; ++k) {
    const VecQ q = ramp(q0, v, 1e-3 * k);
    EXPECT_EQ(from_config.update(k * kMs, q), explicit_params.update(k * kMs, q));
  }
  EXPECT_EQ(from_config.qd(), explicit_params.qd());
}

// --- ForceEstimator ---------------------------------------------------------------------------

Vec3 gravity() { return planner::model::toEigen(config::robot::kGravity); }

Mat3 rotation(double angle, const Vec3& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

/// What the sensor reads (its frame) with the tool's weight, the contact force F_c on the tool
/// (world) and the sensor offset o_s: f_s = R^T (m g + F_c) + o_s.
Vec3 reading(const Mat3& R, const Vec3& F_c, const Vec3& offset) {
  return R.transpose() * (kToolMass * gravity() + F_c) + offset;
}

ForceEstimator makeForceEstimator() {
  return ForceEstimator(kToolMass, gravity(), Vec3::UnitZ(), kForceCutoff, kTareSamples, kMaxGap);
}

const Vec3 kOffset{0.31, -0.22, 0.57};  // [N] sensor frame

TEST(ForceEstimator, BeforeATareThereIsNoEstimate) {
  ForceEstimator est = makeForceEstimator();
  EXPECT_FALSE(est.tared());
  EXPECT_EQ(est.update(0, reading(Mat3::Identity(), Vec3(0, 0, 3), kOffset), Mat3::Identity()),
            ForceEstimateStatus::kNotTared);
  EXPECT_TRUE(est.force().isZero());
  EXPECT_EQ(est.normalForce(), 0.0);
}

TEST(ForceEstimator, TaringLastsItsSampleCountThenTheFilterStarts) {
  ForceEstimator est = makeForceEstimator();
  est.startTare();
  const Mat3 R = rotation(0.4, Vec3(1, 2, 0));
  std::int64_t t = 0;
  for (int k = 0; k < kTareSamples; ++k, t += kMs) {
    EXPECT_EQ(est.update(t, reading(R, Vec3::Zero(), kOffset), R), ForceEstimateStatus::kTaring);
    EXPECT_EQ(est.taring(), k < kTareSamples - 1);
    EXPECT_EQ(est.tared(), k == kTareSamples - 1);
  }
  EXPECT_FALSE(est.taring());
  EXPECT_EQ(est.update(t, reading(R, Vec3::Zero(), kOffset), R), ForceEstimateStatus::kReset);
  EXPECT_EQ(est.update(t + kMs, reading(R, Vec3::Zero(), kOffset), R), ForceEstimateStatus::kOk);
  // A new tare clears the estimate until it completes.
  est.startTare();
  EXPECT_FALSE(est.tared());
  EXPECT_TRUE(est.force().isZero());
  EXPECT_EQ(est.update(t + 2 * kMs, reading(R, Vec3::Zero(), kOffset), R),
            ForceEstimateStatus::kTaring);
}

// The tare's check: readings alternating +-a about the offset along x have an RMS residual of
// exactly a; an offset of |o| is checked against its own bound.
ForceEstimator tareWithSpread(double spread, const Vec3& offset, double max_residual,
                              double max_offset) {
  ForceEstimator est(kToolMass, gravity(), Vec3::UnitZ(), kForceCutoff, kTareSamples, kMaxGap,
                     max_residual, max_offset);
  est.startTare();
  const Mat3 R = rotation(0.4, Vec3(1, 2, 0));
  for (int k = 0; k < kTareSamples; ++k) {
    const Vec3 wobble(k % 2 == 0 ? spread : -spread, 0.0, 0.0);  // sensor frame
    (void)est.update(k * kMs, reading(R, Vec3::Zero(), offset) + wobble, R);
  }
  return est;
}

TEST(ForceEstimator, TareWithinItsBoundsPasses) {
  static_assert(kTareSamples % 2 == 0);  // the alternation averages out exactly
  const ForceEstimator est = tareWithSpread(0.1, kOffset, 0.15, 30.0);
  EXPECT_EQ(est.tareCheck(), TareCheck::kPassed);
  EXPECT_TRUE(est.tared());
  EXPECT_NEAR(est.tareResidual(), 0.1, 1e-9);
}

TEST(ForceEstimator, TareWithTooLargeAFreeAirResidualIsRefused) {
  ForceEstimator est = tareWithSpread(0.2, kOffset, 0.15, 30.0);
  EXPECT_EQ(est.tareCheck(), TareCheck::kResidualTooLarge);
  EXPECT_NEAR(est.tareResidual(), 0.2, 1e-9);
  EXPECT_FALSE(est.tared());  // no estimate: the supervisor never sees the F/T fresh
  const Mat3 R = Mat3::Identity();
  EXPECT_EQ(est.update(kTareSamples * kMs, reading(R, Vec3::Zero(), kOffset), R),
            ForceEstimateStatus::kNotTared);
}

TEST(ForceEstimator, TareWithTooLargeAnOffsetIsRefused) {
  const Vec3 loaded{0.0, 0.0, 31.0};  // [N] |o| beyond 30 N
  const ForceEstimator est = tareWithSpread(0.0, loaded, 0.15, 30.0);
  EXPECT_EQ(est.tareCheck(), TareCheck::kOffsetTooLarge);
  EXPECT_FALSE(est.tared());
  EXPECT_EQ(tareWithSpread(0.0, kOffset, 0.15, 30.0).tareCheck(), TareCheck::kPassed);
}

TEST(ForceEstimator, TheConfiguredEstimatorChecksItsTare) {
  ForceEstimator est;  // config::link's bounds
  est.startTare();
  const Mat3 R = Mat3::Identity();
  for (int k = 0; k < config::control::kTareSamples; ++k) {
    const Vec3 wobble(k % 2 == 0 ? 1.0 : -1.0, 0.0, 0.0);  // 1 N RMS: far beyond the bound
    (void)est.update(k * kMs,
                     R.transpose() * (config::robot::kTool.mass *
                                      planner::model::toEigen(config::robot::kGravity)) +
                         wobble,
                     R);
  }
  EXPECT_EQ(est.tareCheck(), TareCheck::kResidualTooLarge);
}

TEST(ForceEstimator, TareAtOneOrientationRemovesWeightAndOffsetAtOthers) {
  // Tare with the tool pointing down at an angle, then measure at orientations where the
  // weight loads other sensor axes: what remains is the contact force alone.
  const Mat3 tare_orientations[] = {rotation(std::numbers::pi, Vec3::UnitX()),
                                    rotation(2.6, Vec3(1, 0.3, 0))};
  const Mat3 measure_orientations[] = {
      Mat3::Identity(), rotation(std::numbers::pi, Vec3::UnitY()), rotation(1.2, Vec3(0, 1, 1)),
      rotation(-2.0, Vec3(1, -1, 0.5)), rotation(0.7, Vec3(0.2, 0.1, -1))};
  const Vec3 F_c{0.4, -0.25, 3.2};  // [N] world, on the tool
  for (const Mat3& R_tare : tare_orientations) {
    ForceEstimator est = makeForceEstimator();
    est.startTare();
    std::int64_t t = 0;
    for (int k = 0; k < kTareSamples; ++k, t += kMs) {
      (void)est.update(t, reading(R_tare, Vec3::Zero(), kOffset), R_tare);
    }
    ASSERT_TRUE(est.tared());
    EXPECT_LT((est.offset() - kOffset).norm(), 1e-13);
    for (const Mat3& R : measure_orientations) {
      t += 20 * kMs;  // beyond the gap: each orientation restarts the filter at its reading
      EXPECT_EQ(est.update(t, reading(R, F_c, kOffset), R), ForceEstimateStatus::kReset);
      EXPECT_LT((est.rawForce() - F_c).norm(), 1e-13);
      EXPECT_LT((est.force() - F_c).norm(), 1e-13);
      EXPECT_NEAR(est.normalForce(), 3.2, 1e-13);
    }
  }
}

TEST(ForceEstimator, TareAveragesItsSamplesOverOrientationsAndNoise) {
  // The arm may move slowly while taring: each sample subtracts its own weight direction, and
  // noise of zero mean over the tare leaves the offset.
  ForceEstimator est = makeForceEstimator();
  est.startTare();
  for (int k = 0; k < kTareSamples; ++k) {
    const Mat3 R = rotation(0.1 * k, Vec3(0, 1, 0)) * rotation(std::numbers::pi, Vec3::UnitX());
    const Vec3 noise = (k % 2 == 0 ? 1.0 : -1.0) * Vec3(0.02, -0.01, 0.03);
    (void)est.update(k * kMs, reading(R, Vec3::Zero(), kOffset) + noise, R);
  }
  ASSERT_TRUE(est.tared());
  EXPECT_LT((est.offset() - kOffset).norm(), 1e-13);
}

TEST(ForceEstimator, ForceStepFollowsTheExactFirstOrderResponse) {
  ForceEstimator est = makeForceEstimator();
  est.setNormal(Vec3(0, 0.6, 0.8));
  const Mat3 R = rotation(2.8, Vec3(1, 0.2, 0));
  est.startTare();
  std::int64_t t = 0;
  for (int k = 0; k < kTareSamples; ++k, t += kMs) {
    (void)est.update(t, reading(R, Vec3::Zero(), kOffset), R);
  }
  const Vec3 F0{0.1, 0.2, 0.5};
  const Vec3 F1{0.3, 1.5, 4.0};
  const std::int64_t t0 = t;
  ASSERT_EQ(est.update(t0, reading(R, F0, kOffset), R), ForceEstimateStatus::kReset);
  EXPECT_LT((est.force() - F0).norm(), 1e-13);
  const std::int64_t jitter[] = {1'000'000, 700'000, 1'300'000};
  for (int k = 0; k < 30; ++k) {
    t += jitter[k % 3];
    ASSERT_EQ(est.update(t, reading(R, F1, kOffset), R), ForceEstimateStatus::kOk);
    const double s = stepResponse(kForceCutoff, seconds(t - t0));
    const Vec3 expected = F0 + s * (F1 - F0);
    EXPECT_LT((est.force() - expected).norm(), 1e-12) << "sample " << k;
    EXPECT_NEAR(est.normalForce(), Vec3(0, 0.6, 0.8).dot(expected), 1e-12);
    EXPECT_LT((est.rawForce() - F1).norm(), 1e-13);
  }
}

TEST(ForceEstimator, NonFiniteReadingIsRejectedAndTheEstimateKept) {
  ForceEstimator est = makeForceEstimator();
  est.startTare();
  const Mat3 R = Mat3::Identity();
  // A NaN while taring is not counted.
  EXPECT_EQ(est.update(0, Vec3(kNaN, 0, 0), R), ForceEstimateStatus::kNonFinite);
  std::int64_t t = 0;
  for (int k = 0; k < kTareSamples; ++k, t += kMs) {
    (void)est.update(t, reading(R, Vec3::Zero(), kOffset), R);
  }
  ASSERT_TRUE(est.tared());
  EXPECT_LT((est.offset() - kOffset).norm(), 1e-13);
  (void)est.update(t, reading(R, Vec3(0, 0, 2), kOffset), R);
  const Vec3 before = est.force();
  Mat3 bad_R = R;
  bad_R(1, 2) = kNaN;
  EXPECT_EQ(est.update(t + kMs, reading(R, Vec3(0, 0, 9), kOffset), bad_R),
            ForceEstimateStatus::kNonFinite);
  EXPECT_EQ(est.update(t + kMs, Vec3(0, std::numeric_limits<double>::infinity(), 0), R),
            ForceEstimateStatus::kNonFinite);
  EXPECT_EQ(est.force(), before);
}

TEST(ForceEstimator, DefaultsComeFromTheConfig) {
  ForceEstimator est;
  est.startTare();
  const Mat3 R = rotation(std::numbers::pi, Vec3::UnitX());
  const double m = config::robot::kTool.mass;
  const Vec3 weight = m * gravity();
  int k = 0;
  for (; k < config::control::kTareSamples; ++k) {
    EXPECT_EQ(est.update(k * kMs, R.transpose() * weight + kOffset, R),
              ForceEstimateStatus::kTaring);
  }
  ASSERT_TRUE(est.tared());
  const Vec3 F_c{0, 0, 3};
  (void)est.update(k * kMs, R.transpose() * (weight + F_c) + kOffset, R);
  // The configured normal is the pad's (+z).
  EXPECT_NEAR(est.normalForce(), planner::model::toEigen(config::contact::kNormal).dot(F_c), 1e-12);
}

TEST(Estimators, UpdatesDoNotAllocate) {
  JointEstimator joints(configSpeedLimits());
  ForceEstimator force;
  force.startTare();
  const Mat3 R = rotation(0.5, Vec3(1, 1, 0));
  const std::uint64_t allocations = test_support::allocationsDuring([&] {
    for (int k = 0; k < config::control::kTareSamples + 20; ++k) {
      (void)joints.update(k * kMs, testQ() + 1e-3 * k * testSlope());
      (void)force.update(k * kMs, reading(R, Vec3(0, 0, 1), kOffset), R);
    }
  });
  EXPECT_EQ(allocations, 0u);
  EXPECT_TRUE(force.tared());
}

}  // namespace
