// Reference tasks: the paths against their closed-form curves, their analytic derivatives and
// curvature against finite differences of positions, the frame (tangent, normal) against its
// definition, on a flat and a tilted surface; the force profiles against their formulas and
// finite differences; the horizon sampler and its API edge; no allocation.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "config/contact.hpp"
#include "config/planner.hpp"
#include "config/task.hpp"
#include "planner/reference/force_profile.hpp"
#include "planner/reference/horizon.hpp"
#include "planner/reference/path.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using planner::reference::ConfigReferenceHorizon;
using planner::reference::ForceProfile;
using planner::reference::ForceProfileKind;
using planner::reference::Path;
using planner::reference::PathKind;
using planner::reference::PathSample;
using planner::reference::ReferenceHorizon;
using planner::reference::ReferenceKnot;
using planner::reference::ReferenceStatus;
using planner::reference::sampleHorizon;
using Vec3 = Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::array<PathKind, 3> kKinds{PathKind::kCircle, PathKind::kEight, PathKind::kLine};

Vec3 toVec(config::Vec3 v) { return {v.x, v.y, v.z}; }

/// Plane axes of the spec, computed here from their definition.
struct Frame {
  Vec3 c, n, e1, e2;
};

Frame frameOf(const Vec3& c, const Vec3& normal, const Vec3& axis) {
  Frame f;
  f.c = c;
  f.n = normal.normalized();
  f.e1 = (axis - axis.dot(f.n) * f.n).normalized();
  f.e2 = f.n.cross(f.e1);
  return f;
}

/// A tilted surface with an axis that is not in its plane.
const Vec3 kTiltCentre{0.4, 0.1, 0.2};
const Vec3 kTiltNormal{0.3, -0.2, 0.9};
const Vec3 kTiltAxis{1.0, 0.5, 0.2};

Path tiltedPath(PathKind kind, double size, double period) {
  return Path(kind, kTiltCentre, kTiltNormal, kTiltAxis, size, period);
}

/// The configured paths and the same sizes/periods on the tilted surface.
std::vector<Path> allPaths() {
  std::vector<Path> paths;
  for (PathKind kind : kKinds) {
    const Path p = Path::fromConfig(kind);
    paths.push_back(p);
    paths.push_back(tiltedPath(kind, p.size(), p.period()));
  }
  return paths;
}

/// Times across several periods, negative ones and the wrap-around included.
const std::vector<double> kTimes{0.0,  0.37, 1.9,  4.2,   5.0,  7.3,  10.0,
                                 12.6, 15.0, 18.8, 19.99, 23.4, -3.1, 107.7};

/// |a - b| <= tol (|b| + scale).
::testing::AssertionResult vecClose(const Vec3& a, const Vec3& b, double tol, double scale) {
  const double err = (a - b).norm();
  if (err <= tol * (b.norm() + scale)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "|a - b| = " << err << ", |b| = " << b.norm()
                                       << ", a = " << a.transpose() << ", b = " << b.transpose();
}

double omega(const Path& path) { return 2.0 * kPi / path.period(); }

/// Central differences of the sampled positions.
Vec3 fdVelocity(const Path& path, double t, double h) {
  return (path.sample(t + h).p - path.sample(t - h).p) / (2.0 * h);
}
Vec3 fdAcceleration(const Path& path, double t, double h) {
  return (path.sample(t + h).p - 2.0 * path.sample(t).p + path.sample(t - h).p) / (h * h);
}

// ------------------------------------------------------------------------------------------
// Paths: closed-form points.
// ------------------------------------------------------------------------------------------

TEST(Path, CirclePassesThroughClosedFormPointsAtQuarterPeriods) {
  const Path path = Path::fromConfig(PathKind::kCircle);
  const Vec3 c = toVec(config::contact::kPoint);
  const double r = config::task::kCircleRadius;
  const double T = config::task::kCirclePeriod;
  EXPECT_TRUE(vecClose(path.sample(0.0).p, c + r * Vec3::UnitX(), 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(T / 4).p, c + r * Vec3::UnitY(), 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(T / 2).p, c - r * Vec3::UnitX(), 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(3 * T / 4).p, c - r * Vec3::UnitY(), 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(T / 8).p, c + r * Vec3(1, 1, 0).normalized(), 1e-14, 0));
}

TEST(Path, EightPassesThroughClosedFormPointsOfGeronosLemniscate) {
  const Path path = Path::fromConfig(PathKind::kEight);
  const Vec3 c = toVec(config::contact::kPoint);
  const double a = config::task::kEightSize;
  const double T = config::task::kEightPeriod;
  const double h = std::sqrt(0.5);
  EXPECT_TRUE(vecClose(path.sample(0.0).p, c, 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(T / 8).p, c + a * Vec3(h, 0.5, 0), 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(T / 4).p, c + a * Vec3::UnitX(), 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(3 * T / 8).p, c + a * Vec3(h, -0.5, 0), 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(T / 2).p, c, 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(5 * T / 8).p, c + a * Vec3(-h, 0.5, 0), 1e-14, 0));
  EXPECT_TRUE(vecClose(path.sample(3 * T / 4).p, c - a * Vec3::UnitX(), 1e-14, 0));
}

TEST(Path, LineReachesBothEndsAtZeroSpeedAndCrossesTheCentreAtPeakSpeed) {
  const Path path = Path::fromConfig(PathKind::kLine);
  const Vec3 c = toVec(config::contact::kPoint);
  const double L = config::task::kLineLength;
  const double T = config::task::kLinePeriod;
  const PathSample start = path.sample(0.0);
  const PathSample far_end = path.sample(T / 2);
  const PathSample back = path.sample(T);
  EXPECT_TRUE(vecClose(start.p, c - 0.5 * L * Vec3::UnitX(), 1e-14, 0));
  EXPECT_TRUE(vecClose(far_end.p, c + 0.5 * L * Vec3::UnitX(), 1e-14, 0));
  EXPECT_TRUE(vecClose(back.p, start.p, 1e-14, 0));
  for (const PathSample& s : {start, far_end, back}) {
    EXPECT_NEAR(s.speed, 0.0, 1e-15);
    EXPECT_NEAR(s.v.norm(), 0.0, 1e-15);
  }
  // Halfway the cosine time law has its peak speed (L/2) (2 pi / T).
  const PathSample mid = path.sample(T / 4);
  EXPECT_TRUE(vecClose(mid.p, c, 1e-14, 1e-3));
  EXPECT_NEAR(mid.speed, 0.5 * L * 2.0 * kPi / T, 1e-15);
  EXPECT_TRUE(vecClose(path.sample(3 * T / 4).p, c, 1e-14, 1e-3));
}

TEST(Path, ConfiguredPathsLieOnTheConfiguredSurfaceAroundTheContactPoint) {
  const Vec3 c = toVec(config::contact::kPoint);
  for (PathKind kind : kKinds) {
    const Path path = Path::fromConfig(kind);
    EXPECT_TRUE(vecClose(path.centre(), c, 0, 0));
    EXPECT_TRUE(vecClose(path.surfaceNormal(), toVec(config::contact::kNormal), 1e-15, 0));
    EXPECT_TRUE(vecClose(path.e1(), Vec3::UnitX(), 1e-15, 0));
    EXPECT_TRUE(vecClose(path.e2(), Vec3::UnitY(), 1e-15, 0));
  }
  EXPECT_EQ(Path::fromConfig(PathKind::kCircle).period(), config::task::kCirclePeriod);
  EXPECT_EQ(Path::fromConfig(PathKind::kEight).size(), config::task::kEightSize);
  EXPECT_EQ(Path::fromConfig(PathKind::kLine).size(), config::task::kLineLength);
}

// The identification tasks' paths (config::sysid): the probe stands at the contact point, the
// slide is the configured line at its own period.
TEST(Path, ProbeStandsStillAtTheContactPointAndSlideIsTheLineAtItsOwnPeriod) {
  const Path probe = Path::fromConfig(PathKind::kProbe);
  EXPECT_STREQ(toString(probe.kind()), "probe");
  EXPECT_DOUBLE_EQ(probe.period(), config::sysid::kProbeCycles / config::sysid::kProbeFrequency);
  EXPECT_EQ(probe.size(), 0.0);
  EXPECT_FALSE(probe.straight());
  for (const double t : {0.0, 1.3, 7.77, 100.0}) {
    const PathSample s = probe.sample(t);
    EXPECT_TRUE(vecClose(s.p, toVec(config::contact::kPoint), 0, 0)) << t;
    EXPECT_EQ(s.v.norm(), 0.0);
    EXPECT_EQ(s.a.norm(), 0.0);
    EXPECT_EQ(s.speed, 0.0);
    EXPECT_EQ(s.kappa, 0.0);
    EXPECT_TRUE(vecClose(s.tangent, probe.e1(), 0, 0));
    EXPECT_TRUE(vecClose(s.normal, probe.e2(), 0, 0));
  }
  const Path slide = Path::fromConfig(PathKind::kSlide);
  EXPECT_STREQ(toString(slide.kind()), "slide");
  EXPECT_TRUE(slide.straight());
  const Path line(PathKind::kLine, toVec(config::contact::kPoint), toVec(config::contact::kNormal),
                  toVec(config::task::kPathAxis), config::task::kLineLength,
                  config::sysid::kSlidePeriod);
  for (const double t : {0.0, 0.9, 2.0, 5.5, 7.99}) {
    const PathSample a = slide.sample(t), b = line.sample(t);
    EXPECT_TRUE(vecClose(a.p, b.p, 1e-15, 0)) << t;
    EXPECT_TRUE(vecClose(a.v, b.v, 1e-15, 0)) << t;
    EXPECT_TRUE(vecClose(a.normal, b.normal, 0, 0)) << t;
    EXPECT_EQ(a.kappa, 0.0);
  }
}

TEST(Path, TiltedCircleFollowsTheClosedFormInItsPlaneAxes) {
  const double r = 0.03;
  const double T = 7.0;
  const Path path = tiltedPath(PathKind::kCircle, r, T);
  const Frame f = frameOf(kTiltCentre, kTiltNormal, kTiltAxis);
  for (double t : kTimes) {
    const double th = 2.0 * kPi * t / T;
    const Vec3 expected = f.c + r * (std::cos(th) * f.e1 + std::sin(th) * f.e2);
    EXPECT_TRUE(vecClose(path.sample(t).p, expected, 1e-13, 0)) << "t = " << t;
  }
}

// ------------------------------------------------------------------------------------------
// Paths: derivatives and curvature against finite differences.
// ------------------------------------------------------------------------------------------

TEST(Path, VelocityAndAccelerationMatchFiniteDifferencesOfPosition) {
  for (const Path& path : allPaths()) {
    const double h = 1e-4 * path.period();
    const double w = omega(path);
    for (double t : kTimes) {
      const PathSample s = path.sample(t);
      // Scales: the typical speed and acceleration (the line and the eight pass through zero).
      EXPECT_TRUE(vecClose(s.v, fdVelocity(path, t, h), 1e-6, path.size() * w))
          << "kind " << static_cast<int>(path.kind()) << ", t = " << t;
      EXPECT_TRUE(vecClose(s.a, fdAcceleration(path, t, h), 1e-6, path.size() * w * w))
          << "kind " << static_cast<int>(path.kind()) << ", t = " << t;
    }
  }
}

TEST(Path, CircleCurvatureIsInverseRadiusEverywhere) {
  for (const Path& path :
       {Path::fromConfig(PathKind::kCircle), tiltedPath(PathKind::kCircle, 0.02, 3.0)}) {
    for (double t : kTimes) EXPECT_NEAR(path.sample(t).kappa * path.size(), 1.0, 1e-12);
  }
}

TEST(Path, EightCurvatureMatchesCurvatureFromFiniteDifferencesOfPosition) {
  for (const Path& path :
       {Path::fromConfig(PathKind::kEight), tiltedPath(PathKind::kEight, 0.04, 9.0)}) {
    const double h = 1e-4 * path.period();
    for (double t : kTimes) {
      const Vec3 v = fdVelocity(path, t, h);
      const Vec3 a = fdAcceleration(path, t, h);
      const double kappa_fd = v.cross(a).norm() / std::pow(v.norm(), 3);
      EXPECT_NEAR(path.sample(t).kappa, kappa_fd, 1e-6 * (kappa_fd + 1.0 / path.size()))
          << "t = " << t;
    }
    // Tips: 1/a. Crossing: an inflection, 0.
    EXPECT_NEAR(path.sample(path.period() / 4).kappa * path.size(), 1.0, 1e-12);
    EXPECT_NEAR(path.sample(0.0).kappa, 0.0, 1e-12);
  }
}

TEST(Path, LineCurvatureIsZero) {
  for (const Path& path :
       {Path::fromConfig(PathKind::kLine), tiltedPath(PathKind::kLine, 0.2, 4.0)}) {
    for (double t : kTimes) EXPECT_EQ(path.sample(t).kappa, 0.0) << "t = " << t;
    EXPECT_EQ(path.sample(path.period() / 2).kappa, 0.0);
  }
}

TEST(Path, CircleSpeedIsCircumferenceOverPeriod) {
  const Path path = Path::fromConfig(PathKind::kCircle);
  const double expected = 2.0 * kPi * config::task::kCircleRadius / config::task::kCirclePeriod;
  for (double t : kTimes) {
    const PathSample s = path.sample(t);
    EXPECT_NEAR(s.speed, expected, 1e-15);
    EXPECT_NEAR(s.v.norm(), expected, 1e-15);
  }
}

// ------------------------------------------------------------------------------------------
// Paths: frame.
// ------------------------------------------------------------------------------------------

TEST(Path, TangentIsUnitAndAlongVelocity) {
  for (const Path& path : allPaths()) {
    for (double t : kTimes) {
      const PathSample s = path.sample(t);
      EXPECT_NEAR(s.tangent.norm(), 1.0, 1e-14);
      EXPECT_NEAR(s.tangent.dot(s.v), s.speed, 1e-14);
      EXPECT_NEAR(s.speed, s.v.norm(), 1e-15);
    }
  }
}

TEST(Path, NormalIsUnitInPlaneAndPerpendicularToTangent) {
  for (const Path& path : allPaths()) {
    const Frame f = frameOf(path.centre(), path.surfaceNormal(), path.e1());
    for (double t : kTimes) {
      const PathSample s = path.sample(t);
      EXPECT_NEAR(s.normal.norm(), 1.0, 1e-14);
      EXPECT_NEAR(f.n.dot(s.normal), 0.0, 1e-14);
      EXPECT_NEAR(s.tangent.dot(s.normal), 0.0, 1e-14);
    }
  }
}

TEST(Path, CircleNormalPointsToTheCentre) {
  for (const Path& path :
       {Path::fromConfig(PathKind::kCircle), tiltedPath(PathKind::kCircle, 0.02, 3.0)}) {
    for (double t : kTimes) {
      const PathSample s = path.sample(t);
      EXPECT_TRUE(vecClose(s.normal, (path.centre() - s.p) / path.size(), 1e-12, 0));
    }
  }
}

TEST(Path, NormalAccelerationIsCurvatureTimesSpeedSquaredAlongTheNormal) {
  // a - (a.t) t = kappa |v|^2 normal: the normal points to the centre of curvature.
  for (const Path& path : allPaths()) {
    const double w = omega(path);
    for (double t : kTimes) {
      const PathSample s = path.sample(t);
      const Vec3 a_n = s.a - s.a.dot(s.tangent) * s.tangent;
      EXPECT_TRUE(
          vecClose(s.kappa * s.speed * s.speed * s.normal, a_n, 1e-12, path.size() * w * w));
    }
  }
}

TEST(Path, LineTangentFollowsTheSignOfVelocityAndIsPlusAxisAtRest) {
  const Path path = tiltedPath(PathKind::kLine, 0.1, 20.0);
  const Frame f = frameOf(kTiltCentre, kTiltNormal, kTiltAxis);
  EXPECT_TRUE(vecClose(path.sample(0.0).tangent, f.e1, 1e-15, 0));
  EXPECT_TRUE(vecClose(path.sample(20.0).tangent, f.e1, 1e-15, 0));
  for (double t : {0.1, 3.0, 5.0, 9.9}) {
    EXPECT_TRUE(vecClose(path.sample(t).tangent, f.e1, 1e-15, 0));
    EXPECT_TRUE(vecClose(path.sample(t + 10.0).tangent, -f.e1, 1e-15, 0));
  }
  // The normal stays put through the turn-arounds.
  EXPECT_TRUE(vecClose(path.sample(9.9).normal, path.sample(10.1).normal, 0, 0));
}

TEST(Path, IsPeriodic) {
  for (const Path& path : allPaths()) {
    const double T = path.period();
    for (double t : kTimes) {
      const PathSample s0 = path.sample(t);
      for (const PathSample& s : {path.sample(t + T), path.sample(t - T), path.sample(t + 5 * T)}) {
        EXPECT_TRUE(vecClose(s.p, s0.p, 1e-13, 0)) << "t = " << t;
        EXPECT_TRUE(vecClose(s.v, s0.v, 1e-10, path.size() * omega(path)));
        EXPECT_TRUE(vecClose(s.a, s0.a, 1e-10, path.size() * omega(path) * omega(path)));
      }
    }
  }
}

TEST(Path, StaysOnTheSurfacePlaneAlsoWhenTilted) {
  for (const Path& path : allPaths()) {
    const Frame f = frameOf(path.centre(), path.surfaceNormal(), path.e1());
    for (double t : kTimes) {
      const PathSample s = path.sample(t);
      EXPECT_NEAR(f.n.dot(s.p - path.centre()), 0.0, 1e-15);
      EXPECT_NEAR(f.n.dot(s.v), 0.0, 1e-15);
      EXPECT_NEAR(f.n.dot(s.a), 0.0, 1e-15);
    }
  }
  const Path tilted = tiltedPath(PathKind::kCircle, 0.05, 20.0);
  EXPECT_TRUE(vecClose(tilted.surfaceNormal(), kTiltNormal.normalized(), 1e-15, 0));
  EXPECT_NEAR(tilted.e1().dot(kTiltNormal), 0.0, 1e-15);
}

TEST(Path, ConstructorRejectsInvalidParameters) {
  const Vec3 c = kTiltCentre;
  const Vec3 n = kTiltNormal;
  const Vec3 a = kTiltAxis;
  EXPECT_THROW(Path(PathKind::kCircle, c, n, a, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(Path(PathKind::kCircle, c, n, a, 0.1, -1.0), std::invalid_argument);
  EXPECT_THROW(Path(PathKind::kEight, c, n, a, kNaN, 1.0), std::invalid_argument);
  EXPECT_THROW(Path(PathKind::kEight, c, n, a, 0.1, kInf), std::invalid_argument);
  EXPECT_THROW(Path(PathKind::kLine, c, Vec3::Zero(), a, 0.1, 1.0), std::invalid_argument);
  EXPECT_THROW(Path(PathKind::kLine, c, n, 2.0 * n, 0.1, 1.0), std::invalid_argument);
  EXPECT_THROW(Path(PathKind::kLine, Vec3(kNaN, 0, 0), n, a, 0.1, 1.0), std::invalid_argument);
}

TEST(Path, SamplingDoesNotAllocate) {
  const std::vector<Path> paths = allPaths();
  double sink = 0.0;
  const auto count = test_support::allocationsDuring([&] {
    for (const Path& path : paths) {
      for (double t : kTimes) sink += path.sample(t).kappa;
    }
  });
  EXPECT_EQ(count, 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

// ------------------------------------------------------------------------------------------
// Force profiles.
// ------------------------------------------------------------------------------------------

constexpr double kFd = config::task::kNormalForce;
constexpr double kRampTime = config::task::kForceRampTime;
constexpr double kAmplitude = config::task::kForceSineAmplitude;
constexpr double kFrequency = config::task::kForceSineFrequency;

TEST(ForceProfile, ConstantHoldsTheDesiredForce) {
  const ForceProfile f = ForceProfile::fromConfig(ForceProfileKind::kConstant);
  for (double t : kTimes) {
    EXPECT_EQ(f.value(t), kFd);
    EXPECT_EQ(f.rate(t), 0.0);
  }
}

TEST(ForceProfile, RampRisesFromZeroToTheDesiredForceThenHolds) {
  const ForceProfile f = ForceProfile::fromConfig(ForceProfileKind::kRamp);
  EXPECT_EQ(f.value(-1.0), 0.0);
  EXPECT_EQ(f.value(0.0), 0.0);
  EXPECT_NEAR(f.value(0.5 * kRampTime), 0.5 * kFd, 1e-15);
  // Quintic smoothstep at s = 1/4: 10/64 - 15/256 + 6/1024 = 106/1024.
  EXPECT_NEAR(f.value(0.25 * kRampTime), kFd * 106.0 / 1024.0, 1e-15);
  EXPECT_EQ(f.value(kRampTime), kFd);
  EXPECT_EQ(f.value(3.0 * kRampTime), kFd);
  EXPECT_EQ(f.rate(3.0 * kRampTime), 0.0);
  for (double t = 0.0; t < kRampTime; t += 0.01 * kRampTime) {
    EXPECT_GE(f.rate(t), 0.0);
    EXPECT_LE(f.value(t), kFd);
  }
}

TEST(ForceProfile, RampIsContinuousInValueAndRateAtBothEnds) {
  const ForceProfile f = ForceProfile::fromConfig(ForceProfileKind::kRamp);
  const double h = 1e-5 * kRampTime;
  for (double end : {0.0, kRampTime}) {
    EXPECT_NEAR(f.value(end - h), f.value(end + h), 1e-12) << "end " << end;
    EXPECT_NEAR(f.rate(end - h), f.rate(end + h), 1e-8) << "end " << end;
    EXPECT_NEAR(f.rate(end), 0.0, 1e-15);
  }
}

TEST(ForceProfile, SineOscillatesAboutTheDesiredForce) {
  const ForceProfile f = ForceProfile::fromConfig(ForceProfileKind::kSine);
  const double period = 1.0 / kFrequency;
  EXPECT_NEAR(f.value(0.0), kFd, 1e-15);
  EXPECT_NEAR(f.value(0.25 * period), kFd + kAmplitude, 1e-14);
  EXPECT_NEAR(f.value(0.5 * period), kFd, 1e-14);
  EXPECT_NEAR(f.value(0.75 * period), kFd - kAmplitude, 1e-14);
  EXPECT_NEAR(f.rate(0.0), 2.0 * kPi * kFrequency * kAmplitude, 1e-14);
}

TEST(ForceProfile, RateMatchesFiniteDifferencesOfValue) {
  const ForceProfile custom(ForceProfileKind::kSine, 5.0, 1.0, 2.0, 3.0);
  for (const ForceProfile& f : {ForceProfile::fromConfig(ForceProfileKind::kConstant),
                                ForceProfile::fromConfig(ForceProfileKind::kRamp),
                                ForceProfile::fromConfig(ForceProfileKind::kSine), custom}) {
    const double h = 1e-6;
    for (double t : {0.01, 0.3, 0.77, 1.0, 1.5, 1.999, 2.5, 4.0, 11.3}) {
      const double fd = (f.value(t + h) - f.value(t - h)) / (2.0 * h);
      EXPECT_NEAR(f.rate(t), fd, 1e-6 * (std::abs(fd) + kFd / kRampTime))
          << "kind " << static_cast<int>(f.kind()) << ", t = " << t;
    }
  }
}

TEST(ForceProfile, ConstructorRejectsInvalidParameters) {
  const auto kind = ForceProfileKind::kRamp;
  EXPECT_THROW(ForceProfile(kind, kNaN, 1.0, 0.5, 1.0), std::invalid_argument);
  EXPECT_THROW(ForceProfile(kind, 3.0, 0.0, 0.5, 1.0), std::invalid_argument);
  EXPECT_THROW(ForceProfile(kind, 3.0, 1.0, -0.5, 1.0), std::invalid_argument);
  EXPECT_THROW(ForceProfile(kind, 3.0, 1.0, 0.5, -1.0), std::invalid_argument);
  EXPECT_THROW(ForceProfile(kind, 3.0, 1.0, 0.5, kInf), std::invalid_argument);
}

TEST(ForceProfile, EvaluationDoesNotAllocate) {
  const std::array<ForceProfile, 3> profiles{ForceProfile::fromConfig(ForceProfileKind::kConstant),
                                             ForceProfile::fromConfig(ForceProfileKind::kRamp),
                                             ForceProfile::fromConfig(ForceProfileKind::kSine)};
  double sink = 0.0;
  const auto count = test_support::allocationsDuring([&] {
    for (const ForceProfile& f : profiles) {
      for (double t : kTimes) sink += f.value(t) + f.rate(t);
    }
  });
  EXPECT_EQ(count, 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

// ------------------------------------------------------------------------------------------
// Horizon.
// ------------------------------------------------------------------------------------------

TEST(SampleHorizon, FillsAllKnotsAtUniformTimes) {
  const Path path = Path::fromConfig(PathKind::kEight);
  const ForceProfile force = ForceProfile::fromConfig(ForceProfileKind::kSine);
  const double t0 = 3.7;
  const double dt = config::horizon::kDt;
  ConfigReferenceHorizon out{};
  static_assert(std::tuple_size_v<ConfigReferenceHorizon> == config::horizon::kKnots + 1);
  ASSERT_EQ(sampleHorizon(path, force, t0, dt, out), ReferenceStatus::kOk);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double t = t0 + static_cast<double>(k) * dt;
    const PathSample s = path.sample(t);
    EXPECT_EQ(out[k].path.p, s.p) << "k = " << k;
    EXPECT_EQ(out[k].path.v, s.v);
    EXPECT_EQ(out[k].path.a, s.a);
    EXPECT_EQ(out[k].path.tangent, s.tangent);
    EXPECT_EQ(out[k].path.normal, s.normal);
    EXPECT_EQ(out[k].path.kappa, s.kappa);
    EXPECT_EQ(out[k].F_d, force.value(t));
  }
  EXPECT_NEAR(out.back().F_d, force.value(t0 + config::horizon::kKnots * dt), 1e-12);
}

TEST(SampleHorizon, WorksForAnyHorizonLength) {
  const Path path = Path::fromConfig(PathKind::kCircle);
  const ForceProfile force = ForceProfile::fromConfig(ForceProfileKind::kRamp);
  ReferenceHorizon<3> out{};
  ASSERT_EQ(sampleHorizon(path, force, 0.0, 0.5, out), ReferenceStatus::kOk);
  EXPECT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0].F_d, 0.0);
  EXPECT_EQ(out[3].path.p, path.sample(1.5).p);
  EXPECT_EQ(out[3].F_d, force.value(1.5));
}

TEST(SampleHorizon, RejectsNonFiniteOrNonPositiveStepAndLeavesOutputUntouched) {
  const Path path = Path::fromConfig(PathKind::kLine);
  const ForceProfile force = ForceProfile::fromConfig(ForceProfileKind::kConstant);
  ConfigReferenceHorizon out;
  for (ReferenceKnot& knot : out) {
    knot.path.p = Vec3::Constant(42.0);
    knot.path.kappa = -7.0;
    knot.F_d = -1.0;
  }
  const double big = std::numeric_limits<double>::max();
  const std::array<std::array<double, 2>, 8> bad{{{kNaN, 0.02},
                                                  {kInf, 0.02},
                                                  {-kInf, 0.02},
                                                  {0.0, kNaN},
                                                  {0.0, kInf},
                                                  {0.0, 0.0},
                                                  {0.0, -0.02},
                                                  {big, big}}};
  for (const auto& [t0, dt] : bad) {
    EXPECT_EQ(sampleHorizon(path, force, t0, dt, out), ReferenceStatus::kNonFinite)
        << "t0 = " << t0 << ", dt = " << dt;
  }
  for (const ReferenceKnot& knot : out) {
    EXPECT_EQ(knot.path.p, Vec3::Constant(42.0));
    EXPECT_EQ(knot.path.kappa, -7.0);
    EXPECT_EQ(knot.F_d, -1.0);
  }
}

TEST(SampleHorizon, DoesNotAllocate) {
  const Path path = Path::fromConfig(PathKind::kCircle);
  const ForceProfile force = ForceProfile::fromConfig(ForceProfileKind::kSine);
  ConfigReferenceHorizon out{};
  ReferenceStatus status = ReferenceStatus::kNonFinite;
  const auto count = test_support::allocationsDuring(
      [&] { status = sampleHorizon(path, force, 1.0, config::horizon::kDt, out); });
  EXPECT_EQ(count, 0u);
  EXPECT_EQ(status, ReferenceStatus::kOk);
}

}  // namespace
