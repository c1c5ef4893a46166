#include "planner/model/hertz.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/support/no_alloc.hpp"

namespace {

namespace hertz = planner::model::hertz;

// The MODEL.md reference case: E = 50 kPa, nu = 0.49, R = 15 mm.
constexpr double kE = 50e3;
constexpr double kNu = 0.49;
constexpr double kR = 0.015;

double eStar() { return kE / (1.0 - kNu * kNu); }

TEST(Hertz, EffectiveModulusIsYoungOverOneMinusNuSquared) {
  EXPECT_NEAR(hertz::effectiveModulus(kE, kNu), 50e3 / 0.7599, 1e-9 * 50e3);
  EXPECT_DOUBLE_EQ(hertz::effectiveModulus(kE, 0.0), kE);
}

TEST(Hertz, IndentationAtThreeNewtonsIsAboutFourPointThreeMillimetres) {
  const double d = hertz::indentation(3.0, eStar(), kR);
  EXPECT_NEAR(d, 4.27e-3, 0.02 * 4.27e-3);
  // The textbook law evaluated independently (pow with a floating-point exponent).
  const double reference = std::pow(9.0 * 9.0 / (16.0 * eStar() * eStar() * kR), 1.0 / 3.0);
  EXPECT_NEAR(d, reference, 1e-12 * reference);
}

TEST(Hertz, IndentationScalesAsForceToTheTwoThirds) {
  // Guards against the paper's pow(x, 1/3) slip, which made d independent of F.
  const double d1 = hertz::indentation(1.0, eStar(), kR);
  const double d8 = hertz::indentation(8.0, eStar(), kR);
  EXPECT_NEAR(d8 / d1, 4.0, 1e-12);
}

TEST(Hertz, StiffnessAtThreeNewtonsIsAboutTenFiftyNewtonsPerMetre) {
  const double K = hertz::stiffness(3.0, eStar(), kR);
  EXPECT_NEAR(K, 1050.0, 0.02 * 1050.0);
  const double reference = std::pow(6.0 * eStar() * eStar() * kR * 3.0, 1.0 / 3.0);
  EXPECT_NEAR(K, reference, 1e-12 * reference);
}

TEST(Hertz, StiffnessEqualsNumericalDerivativeOfNormalForce) {
  for (double F : {0.05, 0.3, 1.0, 3.0, 6.0, 15.0}) {
    const double d = hertz::indentation(F, eStar(), kR);
    const double h = 1e-6 * d;
    const double dF_dd =
        (hertz::normalForce(d + h, eStar(), kR) - hertz::normalForce(d - h, eStar(), kR)) /
        (2.0 * h);
    const double K = hertz::stiffness(F, eStar(), kR);
    EXPECT_NEAR(K, dF_dd, 1e-7 * K) << "F = " << F;
  }
}

TEST(Hertz, NormalForceInvertsIndentationOverTheWorkingRange) {
  for (double F = 0.01; F <= 20.0; F *= 1.1) {
    const double back = hertz::normalForce(hertz::indentation(F, eStar(), kR), eStar(), kR);
    EXPECT_NEAR(back, F, 1e-12 * F) << "F = " << F;
  }
}

TEST(Hertz, ContactRadiusMatchesJohnsonsRadiusFormula) {
  // Johnson eq. 4.22: a^3 = 3 F R / (4 E*), independent of the route through d.
  for (double F : {0.5, 3.0, 10.0}) {
    const double a = hertz::contactRadius(hertz::indentation(F, eStar(), kR), kR);
    const double reference = std::pow(3.0 * F * kR / (4.0 * eStar()), 1.0 / 3.0);
    EXPECT_NEAR(a, reference, 1e-12 * reference) << "F = " << F;
  }
  EXPECT_NEAR(hertz::contactRadius(4e-3, kR), std::sqrt(6e-5), 1e-15);
}

TEST(Hertz, MeanPressureIsTwoThirdsOfJohnsonsPeakPressure) {
  // Johnson eq. 4.23: p_0 = (6 F E*^2 / (pi^3 R^2))^(1/3) = 3/2 p_m.
  const double F = 3.0;
  const double a = hertz::contactRadius(hertz::indentation(F, eStar(), kR), kR);
  const double p0 =
      std::pow(6.0 * F * eStar() * eStar() / (std::pow(std::numbers::pi, 3) * kR * kR), 1.0 / 3.0);
  EXPECT_NEAR(hertz::meanPressure(F, a), p0 / 1.5, 1e-11 * p0);
  EXPECT_NEAR(hertz::meanPressure(2.0, 0.01), 2.0 / (std::numbers::pi * 1e-4), 1e-9);
}

TEST(Hertz, FrictionFactorFollowsThePapersCorrection) {
  const double a = 8e-3;
  EXPECT_NEAR(hertz::frictionFactor(a, kR, kNu), 1.0 - 0.02 * 3.0 * 64e-6 / (10.0 * 225e-6), 1e-15);
  EXPECT_DOUBLE_EQ(hertz::frictionFactor(a, kR, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(hertz::frictionFactor(0.0, kR, 0.3), 1.0);
}

TEST(Hertz, NonPositiveInputsGiveZero) {
  EXPECT_EQ(hertz::indentation(-1.0, eStar(), kR), 0.0);
  EXPECT_EQ(hertz::indentation(0.0, eStar(), kR), 0.0);
  EXPECT_EQ(hertz::normalForce(-1e-3, eStar(), kR), 0.0);
  EXPECT_EQ(hertz::contactRadius(-1e-3, kR), 0.0);
  EXPECT_EQ(hertz::stiffness(-2.0, eStar(), kR), 0.0);
  EXPECT_EQ(hertz::meanPressure(3.0, 0.0), 0.0);
}

TEST(Hertz, NanInputsPropagate) {
  const double nan = std::nan("");
  EXPECT_TRUE(std::isnan(hertz::indentation(nan, eStar(), kR)));
  EXPECT_TRUE(std::isnan(hertz::normalForce(nan, eStar(), kR)));
  EXPECT_TRUE(std::isnan(hertz::stiffness(nan, eStar(), kR)));
  EXPECT_TRUE(std::isnan(hertz::surfaceStress(nan, kNu).sigma_r));
}

// ---- Appendix A stresses (Johnson eq. 3.41 with p_0 = 3/2 p_m) ------------------------------

/// The textbook inside-the-circle formulas, evaluated directly (fine away from rho = 0).
hertz::StressRatios naiveStress(double rho, double nu) {
  const double x = rho * rho;
  const double w = std::sqrt(1.0 - x);
  const double b = 0.5 * (1.0 - 2.0 * nu) * (1.0 - std::pow(1.0 - x, 1.5)) / x;
  return {-1.5 * w, b - 1.5 * w, -b - 3.0 * nu * w};
}

TEST(HertzStress, NormalStressAtTheCentreIsMinusThreeHalvesOfMeanPressure) {
  EXPECT_DOUBLE_EQ(hertz::surfaceStress(0.0, kNu).sigma_z, -1.5);
}

TEST(HertzStress, RadialAndHoopStressesAreEqualAtTheCentre) {
  for (double nu : {0.0, 0.3, kNu}) {
    const hertz::StressRatios s = hertz::surfaceStress(0.0, nu);
    EXPECT_NEAR(s.sigma_r, -(1.0 + 2.0 * nu) * 0.75, 1e-15) << "nu = " << nu;
    EXPECT_NEAR(s.sigma_theta, -(1.0 + 2.0 * nu) * 0.75, 1e-15) << "nu = " << nu;
  }
}

TEST(HertzStress, AtTheEdgeRadialStressIsTensileAndOpposesHoopStress) {
  for (double nu : {0.0, 0.3, kNu}) {
    const hertz::StressRatios s = hertz::surfaceStress(1.0, nu);
    EXPECT_NEAR(s.sigma_z, 0.0, 1e-15);
    EXPECT_NEAR(s.sigma_r, 0.5 * (1.0 - 2.0 * nu), 1e-15) << "nu = " << nu;
    EXPECT_NEAR(s.sigma_theta, -0.5 * (1.0 - 2.0 * nu), 1e-15) << "nu = " << nu;
  }
}

TEST(HertzStress, MatchesTheTextbookFormulaAwayFromTheCentre) {
  for (double rho = 0.05; rho <= 1.0; rho += 0.05) {
    const hertz::StressRatios s = hertz::surfaceStress(rho, 0.3);
    const hertz::StressRatios ref = naiveStress(rho, 0.3);
    EXPECT_NEAR(s.sigma_z, ref.sigma_z, 1e-12) << "rho = " << rho;
    EXPECT_NEAR(s.sigma_r, ref.sigma_r, 1e-12) << "rho = " << rho;
    EXPECT_NEAR(s.sigma_theta, ref.sigma_theta, 1e-12) << "rho = " << rho;
  }
}

TEST(HertzStress, IsContinuousAsRhoTendsToZero) {
  const hertz::StressRatios centre = hertz::surfaceStress(0.0, 0.3);
  for (double rho : {1e-3, 1e-5, 1e-8, 1e-12, 1e-160}) {
    const hertz::StressRatios s = hertz::surfaceStress(rho, 0.3);
    // All three are smooth in rho^2, so the gap is O(rho^2).
    const double tol = 2.0 * rho * rho + 1e-15;
    EXPECT_NEAR(s.sigma_z, centre.sigma_z, tol) << "rho = " << rho;
    EXPECT_NEAR(s.sigma_r, centre.sigma_r, tol) << "rho = " << rho;
    EXPECT_NEAR(s.sigma_theta, centre.sigma_theta, tol) << "rho = " << rho;
  }
}

TEST(HertzStress, RadialPlusHoopIsMinusOnePlusTwoNuTimesThreeHalvesRoot) {
  // Johnson: sigma_r + sigma_theta = -(1 + 2 nu) p_0 sqrt(1 - rho^2) inside the circle.
  for (double rho = 0.0; rho <= 1.0; rho += 0.125) {
    const hertz::StressRatios s = hertz::surfaceStress(rho, kNu);
    EXPECT_NEAR(s.sigma_r + s.sigma_theta, -(1.0 + 2.0 * kNu) * 1.5 * std::sqrt(1.0 - rho * rho),
                1e-14)
        << "rho = " << rho;
  }
}

TEST(HertzStress, OutsideTheCircleRadialStressDecaysAsOneOverRhoSquared) {
  const hertz::StressRatios s = hertz::surfaceStress(2.0, kNu);
  EXPECT_EQ(s.sigma_z, 0.0);
  EXPECT_NEAR(s.sigma_r, 0.5 * (1.0 - 2.0 * kNu) / 4.0, 1e-15);
  EXPECT_NEAR(s.sigma_theta, -0.5 * (1.0 - 2.0 * kNu) / 4.0, 1e-15);
}

TEST(HertzStress, NormalStressIntegratedOverTheContactDiscGivesBackTheForce) {
  const double F = 3.0;
  const double a = hertz::contactRadius(hertz::indentation(F, eStar(), kR), kR);
  const double p_m = hertz::meanPressure(F, a);
  // F = int_0^a 2 pi r (-sigma_z) dr; r = a sin(phi) removes the square-root edge singularity.
  const int n = 2000;  // Simpson intervals (even)
  const double h = 0.5 * std::numbers::pi / n;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double phi = i * h;
    const double r = a * std::sin(phi);
    const double f = -p_m * hertz::surfaceStress(r / a, kNu).sigma_z * 2.0 * std::numbers::pi * r *
                     a * std::cos(phi);
    sum += (i == 0 || i == n ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0)) * f;
  }
  EXPECT_NEAR(sum * h / 3.0, F, 1e-9 * F);
}

TEST(Hertz, AllocatesNothing) {
  double sink = 0.0;
  const auto count = test_support::allocationsDuring([&] {
    const double Es = hertz::effectiveModulus(kE, kNu);
    const double d = hertz::indentation(3.0, Es, kR);
    const double a = hertz::contactRadius(d, kR);
    const hertz::StressRatios s = hertz::surfaceStress(0.5, kNu);
    sink = hertz::normalForce(d, Es, kR) + hertz::stiffness(3.0, Es, kR) +
           hertz::meanPressure(3.0, a) + hertz::frictionFactor(a, kR, kNu) + s.sigma_r;
  });
  EXPECT_EQ(count, 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
