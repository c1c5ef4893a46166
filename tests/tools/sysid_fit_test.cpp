// The pad's identification fits (tools/sysid/fit) on synthetic data made from known parameters
// with the Hertz and friction laws written out here (not the fit's own code), with noise and
// outliers; each checked against the truth and against an independent estimator: a brute-force
// grid over (E, offset) for the Hertz fit, ordinary least squares by QR for the friction fit.
// The models' evaluations (hertzDepth, frictionForce, huberWeight: the plot's fitted curves)
// against the same laws written out.

#include "tools/sysid/fit.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "config/tools/sysid.hpp"

namespace {

constexpr double kR = 0.015;      // [m] tip radius
constexpr double kNu = 0.49;      // [-]
constexpr double kE = 50e3;       // [Pa] the truth
constexpr double kMu = 0.4512;    // [-]
constexpr double kKd = 13.13;     // [N s/m]
constexpr double kNoise = 0.02;   // [N] sensor sigma
constexpr double kOffset = 4e-4;  // [m] indentation already reached when contact is detected

double hertzForce(double d, double E) {  // F = 4/3 E/(1-nu^2) sqrt(R) d^1.5
  return d <= 0 ? 0.0 : 4.0 / 3.0 * E / (1.0 - kNu * kNu) * std::sqrt(kR) * std::pow(d, 1.5);
}

double frictionForce(double Fn, double v, double E, double mu, double kd) {
  const double Es = E / (1.0 - kNu * kNu);
  const double d = std::pow(9.0 * Fn * Fn / (16.0 * Es * Es * kR), 1.0 / 3.0);
  const double a2 = kR * d;
  return mu * Fn * (1.0 + (2.0 * kNu - 1.0) * 3.0 * a2 / (10.0 * kR * kR)) + kd * v;
}

constexpr double kCompliance = 1.0 / 4e4;  // [m/N] the simulator's pad servo

/// Cyclic indentation to about 6 N: the tip's travel below the detected contact height (the
/// indentation, less what preceded the detection, plus the mount's yield), forces with noise.
std::vector<sysid::IndentationSample> indentation(double noise, unsigned seed,
                                                  double compliance = 0.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  std::vector<sysid::IndentationSample> out;
  constexpr int kSamples = 2000;
  constexpr double kTrueMax = 6.5e-3;  // [m]
  for (int i = 0; i < kSamples; ++i) {
    const double phase = 2.0 * 3.14159265358979 * 3.0 * i / kSamples;       // three cycles
    const double d_true = 0.5 * kTrueMax * (1.0 - std::cos(phase)) - 5e-4;  // some free air
    const double F = hertzForce(d_true, kE);
    out.push_back({d_true - kOffset + compliance * F, F + n(rng)});
  }
  return out;
}

std::vector<sysid::SlidingSample> sliding(double noise, double outlier_rate, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<sysid::SlidingSample> out;
  for (const double Fn : {1.0, 2.0, 3.0, 4.0, 5.0}) {
    for (const double v : {0.005, 0.01, 0.02, 0.04}) {
      for (int k = 0; k < 100; ++k) {
        double f = frictionForce(Fn + n(rng), v, kE, kMu, kKd) + n(rng);
        if (u(rng) < outlier_rate) f += 1.0 + 2.0 * u(rng);  // stick-slip bursts: one-sided
        out.push_back({Fn + n(rng), v, f});
      }
    }
  }
  return out;
}

TEST(SysidHertz, RecoversModulusOffsetAndMountComplianceFromNoisyIndentation) {
  const auto data = indentation(kNoise, 1, kCompliance);
  const sysid::HertzFit fit = sysid::fitHertz(data, kR, kNu);
  ASSERT_EQ(fit.status, sysid::FitStatus::kOk) << sysid::toString(fit.status);
  EXPECT_NEAR(fit.young_modulus.value, kE, 0.01 * kE);
  EXPECT_NEAR(fit.offset.value, kOffset, 2e-5);
  EXPECT_NEAR(fit.compliance.value, kCompliance, 0.1 * kCompliance);
  // The truth inside a few half-widths, and the half-widths small but not zero.
  EXPECT_LT(std::abs(fit.young_modulus.value - kE), 4 * fit.young_modulus.half_width);
  EXPECT_GT(fit.young_modulus.half_width, 0.0);
  EXPECT_LT(fit.young_modulus.half_width, 0.02 * kE);
  EXPECT_GT(fit.r_squared, 0.999);
}

TEST(SysidHertz, AgreesWithTheRigidMountFitWhereTheMountIsRigid) {
  const auto data = indentation(kNoise, 7);
  const sysid::HertzFit inverse = sysid::fitHertz(data, kR, kNu);
  const sysid::HertzFit rigid = sysid::fitHertzRigidMount(data, kR, kNu);
  ASSERT_EQ(inverse.status, sysid::FitStatus::kOk);
  ASSERT_EQ(rigid.status, sysid::FitStatus::kOk);
  EXPECT_NEAR(inverse.young_modulus.value, rigid.young_modulus.value, 5e-3 * kE);
  EXPECT_NEAR(inverse.offset.value, rigid.offset.value, 2e-5);
  EXPECT_NEAR(inverse.compliance.value, 0.0, 0.1 * kCompliance);
  EXPECT_NEAR(rigid.rms, kNoise, 0.2 * kNoise);  // the rigid fit's residual is the force noise
  // On a compliant mount the rigid fit takes the mount's yield for indentation.
  const auto compliant = indentation(kNoise, 7, kCompliance);
  EXPECT_LT(sysid::fitHertzRigidMount(compliant, kR, kNu).young_modulus.value, 0.98 * kE);
  EXPECT_NEAR(sysid::fitHertz(compliant, kR, kNu).young_modulus.value, kE, 0.01 * kE);
}

TEST(SysidHertz, RigidMountFitIsTheLeastSquaresMinimumThatABruteForceGridFinds) {
  const auto data = indentation(5 * kNoise, 2);
  const sysid::HertzFit fit = sysid::fitHertzRigidMount(data, kR, kNu);
  ASSERT_EQ(fit.status, sysid::FitStatus::kOk);
  const auto ssr = [&](double E, double off) {
    double s = 0;
    for (const auto& x : data) {
      if (x.force < config::sysid::kContactForce || x.depth <= 0) continue;
      const double r = x.force - hertzForce(x.depth + off, E);
      s += r * r;
    }
    return s;
  };
  // Grid around the truth, refined twice: its minimum must not beat the fit's.
  double best_E = kE, best_off = 0, best = std::numeric_limits<double>::infinity();
  double span_E = 0.2 * kE, span_off = 1e-3;
  for (int level = 0; level < 3; ++level) {
    const double cE = best_E, cOff = best_off;
    for (int i = -40; i <= 40; ++i) {
      for (int j = -40; j <= 40; ++j) {
        const double E = cE + span_E * i / 40.0, off = cOff + span_off * j / 40.0;
        const double s = ssr(E, off);
        if (s < best) {
          best = s;
          best_E = E;
          best_off = off;
        }
      }
    }
    span_E /= 20.0;
    span_off /= 20.0;
  }
  EXPECT_LE(ssr(fit.young_modulus.value, fit.offset.value), best * (1.0 + 1e-9));
  EXPECT_NEAR(fit.young_modulus.value, best_E, 1e-3 * kE);
  EXPECT_NEAR(fit.offset.value, best_off, 1e-6);
}

TEST(SysidHertz, FailsLoudlyOnDataWithoutContactOrWithNonFiniteSamples) {
  for (const auto fit : {&sysid::fitHertz, &sysid::fitHertzRigidMount}) {
    std::vector<sysid::IndentationSample> air(500, {1e-3, 0.01});
    EXPECT_EQ(fit(air, kR, kNu).status, sysid::FitStatus::kNoContact);
    EXPECT_EQ(fit({}, kR, kNu).status, sysid::FitStatus::kNoContact);
    auto data = indentation(kNoise, 3);
    data[10].force = std::nan("");
    EXPECT_EQ(fit(data, kR, kNu).status, sysid::FitStatus::kNonFinite);
    EXPECT_EQ(fit(indentation(kNoise, 3), -kR, kNu).status, sysid::FitStatus::kBadModel);
    EXPECT_EQ(fit(indentation(kNoise, 3), kR, 0.5).status, sysid::FitStatus::kBadModel);
  }
  // Pressed at one force only: the modulus cannot be told from the offset.
  std::vector<sysid::IndentationSample> constant(500, {3e-3, 3.0});
  EXPECT_EQ(sysid::fitHertz(constant, kR, kNu).status, sysid::FitStatus::kNoContact);
}

TEST(SysidHertz, ModelDepthIsTheInverseLawWithTheMountsComplianceLessTheOffset) {
  sysid::HertzFit fit;
  fit.young_modulus.value = kE;
  fit.offset.value = kOffset;
  fit.compliance.value = kCompliance;
  const double Es = kE / (1.0 - kNu * kNu);
  for (const double F : {0.2, 1.0, 3.7, 6.5}) {
    // depth = (9 F^2 / (16 E*^2 R))^(1/3) + compliance F - offset (fit.hpp's fitHertz).
    const double closed_form =
        std::pow(9.0 * F * F / (16.0 * Es * Es * kR), 1.0 / 3.0) + kCompliance * F - kOffset;
    EXPECT_NEAR(sysid::hertzDepth(fit, F, kR, kNu), closed_form, 1e-12) << F;
  }
  EXPECT_DOUBLE_EQ(sysid::hertzDepth(fit, 0.0, kR, kNu), -kOffset);
  // Rigid and without offset it inverts the forward law F = 4/3 E* sqrt(R) d^(3/2).
  fit.offset.value = 0.0;
  fit.compliance.value = 0.0;
  for (const double F : {0.5, 2.0, 6.0}) {
    EXPECT_NEAR(hertzForce(sysid::hertzDepth(fit, F, kR, kNu), kE), F, 1e-12 * F) << F;
  }
}

TEST(SysidFriction, ModelForceIsTheFrictionLawAtTheSamplesNormalForceAndSpeed) {
  sysid::FrictionFit fit;
  fit.mu.value = kMu;
  fit.k_d.value = kKd;
  for (const double Fn : {0.3, 2.0, 5.5}) {
    for (const double v : {0.0, 0.004, 0.05}) {
      const sysid::SlidingSample s{Fn, v, 123.0};  // the measured friction plays no part
      EXPECT_NEAR(sysid::frictionForce(fit, s, kR, kNu, kE), frictionForce(Fn, v, kE, kMu, kKd),
                  1e-12)
          << Fn << " " << v;
    }
  }
}

TEST(SysidFriction, FinalWeightsAreInTheUnitIntervalAndBelowOneForPlantedOutliers) {
  auto data = sliding(kNoise, 0.0, 8);
  constexpr std::size_t kEvery = 40;  // one planted outlier in 40 samples
  constexpr double kBurst = 1.5;      // [N] some 50 robust sigmas
  for (std::size_t i = 0; i < data.size(); i += kEvery) data[i].friction += kBurst;
  data.push_back({3.0, 0.0, 1.0});  // sticking: left out of the fit
  const sysid::FrictionFit fit = sysid::fitFriction(data, kR, kNu, kE);
  ASSERT_EQ(fit.status, sysid::FitStatus::kOk) << sysid::toString(fit.status);
  const sysid::SlidingSample sticking = data.back();
  data.pop_back();
  EXPECT_EQ(sysid::huberWeight(fit, sticking, kR, kNu, kE), 0.0);
  int below_one = 0;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const double w = sysid::huberWeight(fit, data[i], kR, kNu, kE);
    ASSERT_GT(w, 0.0) << i;
    ASSERT_LE(w, 1.0) << i;
    below_one += w < 1.0;
    // Huber's weight min(1, k / |r|), k = kHuberK x the fit's scale, r from the law above.
    const double r = data[i].friction - frictionForce(data[i].normal_force, data[i].speed, kE,
                                                      fit.mu.value, fit.k_d.value);
    EXPECT_NEAR(w, std::min(1.0, config::sysid::kHuberK * fit.scale / std::abs(r)), 1e-9) << i;
    if (i % kEvery == 0) {
      EXPECT_LT(w, 0.1) << i;
    }
  }
  EXPECT_EQ(below_one, fit.downweighted);
}

TEST(SysidFriction, RecoversMuAndDampingDespiteOutliers) {
  const auto data = sliding(kNoise, 0.05, 4);
  const sysid::FrictionFit fit = sysid::fitFriction(data, kR, kNu, kE);
  ASSERT_EQ(fit.status, sysid::FitStatus::kOk) << sysid::toString(fit.status);
  EXPECT_NEAR(fit.mu.value, kMu, 0.02 * kMu);
  EXPECT_NEAR(fit.k_d.value, kKd, 0.05 * kKd);
  EXPECT_GT(fit.downweighted, 0);
  EXPECT_GT(fit.mu.half_width, 0.0);
  EXPECT_GT(fit.r_squared, 0.5);
  // Ordinary least squares is pulled by the one-sided outliers well beyond the robust fit.
  Eigen::MatrixXd X(static_cast<Eigen::Index>(data.size()), 2);
  Eigen::VectorXd y(static_cast<Eigen::Index>(data.size()));
  for (std::size_t i = 0; i < data.size(); ++i) {
    const double Fn = data[i].normal_force;
    const double f0 = frictionForce(Fn, 0.0, kE, 1.0, 0.0);  // F_n times the size factor
    X(static_cast<Eigen::Index>(i), 0) = f0;
    X(static_cast<Eigen::Index>(i), 1) = data[i].speed;
    y(static_cast<Eigen::Index>(i)) = data[i].friction;
  }
  const Eigen::Vector2d ols = X.colPivHouseholderQr().solve(y);
  EXPECT_GT(std::abs(ols[0] - kMu), 3 * std::abs(fit.mu.value - kMu));
}

TEST(SysidFriction, EqualsOrdinaryLeastSquaresByQrOnCleanData) {
  const auto data = sliding(0.0, 0.0, 5);
  const sysid::FrictionFit fit = sysid::fitFriction(data, kR, kNu, kE);
  ASSERT_EQ(fit.status, sysid::FitStatus::kOk);
  EXPECT_NEAR(fit.mu.value, kMu, 1e-9);
  EXPECT_NEAR(fit.k_d.value, kKd, 1e-7);
  EXPECT_NEAR(fit.r_squared, 1.0, 1e-12);
}

TEST(SysidFriction, FailsLoudlyWithoutSlidingContact) {
  std::vector<sysid::SlidingSample> still(500, {3.0, 0.0, 1.0});  // pressed, not sliding
  EXPECT_EQ(sysid::fitFriction(still, kR, kNu, kE).status, sysid::FitStatus::kNoContact);
  std::vector<sysid::SlidingSample> air(500, {0.0, 0.02, 0.0});
  EXPECT_EQ(sysid::fitFriction(air, kR, kNu, kE).status, sysid::FitStatus::kNoContact);
  auto data = sliding(kNoise, 0.0, 6);
  data[3].speed = std::numeric_limits<double>::infinity();
  EXPECT_EQ(sysid::fitFriction(data, kR, kNu, kE).status, sysid::FitStatus::kNonFinite);
  EXPECT_EQ(sysid::fitFriction(sliding(kNoise, 0.0, 6), kR, kNu, 0.0).status,
            sysid::FitStatus::kBadModel);
}

}  // namespace
