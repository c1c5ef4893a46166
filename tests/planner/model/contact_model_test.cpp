#include "planner/model/contact_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "config/contact.hpp"
#include "config/robot.hpp"
#include "planner/model/hertz.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using planner::model::CentripetalConstraint;
using planner::model::ContactModel;
using planner::model::ForceRate;
using planner::model::Mat3;
using planner::model::Smoothed;
using planner::model::Stiffness;
using planner::model::Vec3;
namespace hertz = planner::model::hertz;

/// The configured model with the surface normal tilted away from z.
ContactModel tiltedModel() {
  ContactModel m = ContactModel::fromConfig();
  m.n = Vec3(0.3, -0.2, 0.9).normalized();
  return m;
}

/// Two unit vectors completing n to a right-handed orthonormal basis.
void tangentBasis(const Vec3& n, Vec3& e1, Vec3& e2) {
  e1 = n.cross(Vec3::UnitX());
  if (e1.norm() < 0.1) e1 = n.cross(Vec3::UnitY());
  e1.normalize();
  e2 = n.cross(e1);
}

/// Central finite-difference Jacobian of f: R^3 -> R^3 at x, step relative to |x|.
template <class F>
Mat3 numericalJacobian(F&& f, const Vec3& x, double scale) {
  const double h = 1e-6 * std::max(x.norm(), scale);
  Mat3 J;
  for (int j = 0; j < 3; ++j) {
    Vec3 xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    J.col(j) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

/// Relative-plus-absolute matrix comparison: |A - B| <= tol (|B| + 1) in the Frobenius norm.
::testing::AssertionResult matricesClose(const Mat3& A, const Mat3& B, double tol) {
  const double err = (A - B).norm();
  if (err <= tol * (B.norm() + 1.0)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "error " << err << " vs |ref| " << B.norm() << "\nanalytic:\n"
         << A << "\nnumerical:\n"
         << B;
}

struct State {
  Vec3 v, a, F;
};

/// Random contact state: F_n in [0.2, 8] N with a tangential part, |v| in [0.005, 0.3] m/s in a
/// random direction, a random acceleration up to 3 m/s^2.
State randomState(const ContactModel& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::uniform_real_distribution<double> fn(0.2, 8.0);
  std::uniform_real_distribution<double> speed(0.005, 0.3);
  auto direction = [&] {
    Vec3 d;
    do {
      d = Vec3(uni(rng), uni(rng), uni(rng));
    } while (d.norm() < 0.1 || d.norm() > 1.0);
    return Vec3(d.normalized());
  };
  const double F_n = fn(rng);
  Vec3 F_t = direction();
  F_t -= m.n.dot(F_t) * m.n;
  State s;
  s.F = F_n * m.n + 0.5 * F_n * F_t;
  s.v = speed(rng) * direction();
  s.a = 3.0 * uni(rng) * direction();
  return s;
}

// ---- parameters and the exact law ----------------------------------------------------------

TEST(ContactModel, FromConfigUsesLumpedModulusToolRadiusAndUnitNormal) {
  const ContactModel m = ContactModel::fromConfig();
  const double E = config::contact::kYoungModulus, nu = config::contact::kPoisson;
  EXPECT_NEAR(m.E_star, E / (1.0 - nu * nu), 1e-9 * E);
  EXPECT_EQ(m.R, config::robot::kTool.tip_radius);
  EXPECT_EQ(m.nu, nu);
  EXPECT_EQ(m.mu, config::contact::kFriction);
  EXPECT_EQ(m.k_d, config::contact::kDamping);
  EXPECT_EQ(m.eps_v, config::contact::kVelocityEps);
  EXPECT_EQ(m.eps_F, config::contact::kForceEps);
  EXPECT_NEAR(m.n.norm(), 1.0, 1e-15);
  EXPECT_NEAR(m.n.z(), config::contact::kNormal.z, 1e-12);
  EXPECT_EQ(m.p_s.x(), config::contact::kPoint.x);
}

TEST(Friction, ExactLawOpposesSlidingWithHandComputedMagnitude) {
  const ContactModel m = ContactModel::fromConfig();  // n = z
  const double F_n = 2.0;
  const Vec3 v_t(0.03, -0.04, 0.0);  // |v_t| = 0.05 m/s
  // Hand evaluation of the law: d = (9 F^2 / (16 E*^2 R))^(1/3), a^2 = R d.
  const double d = std::pow(9.0 * F_n * F_n / (16.0 * m.E_star * m.E_star * m.R), 1.0 / 3.0);
  const double a2 = m.R * d;
  const double magnitude =
      m.mu * F_n * (1.0 + (2.0 * m.nu - 1.0) * 3.0 * a2 / (10.0 * m.R * m.R)) + m.k_d * 0.05;
  const Vec3 expected = -magnitude * Vec3(0.6, -0.8, 0.0);
  const Vec3 got = planner::model::frictionForceExact(m, F_n, v_t);
  EXPECT_LT((got - expected).norm(), 1e-12 * magnitude) << got.transpose();
  // Sanity of the hand numbers: mu F_n (1 - 0.006 d/R) + k_d |v|, d/R = 0.2175 at 2 N.
  EXPECT_NEAR(magnitude, 0.9024 * (1.0 - 0.006 * 0.2175) + 0.6565, 2e-4);
}

TEST(Friction, HasNoNormalComponentEvenForAVelocityWithANormalPart) {
  const ContactModel m = tiltedModel();
  const Vec3 v = 0.05 * Vec3(1.0, 2.0, -0.5).normalized() + 0.1 * m.n;
  const Vec3 exact = planner::model::frictionForceExact(m, 3.0, v);
  const Vec3 smooth = planner::model::frictionForce(m, 3.0, v);
  EXPECT_GT(exact.norm(), 1.0);
  EXPECT_NEAR(m.n.dot(exact), 0.0, 1e-14);
  EXPECT_NEAR(m.n.dot(smooth), 0.0, 1e-14);
  // And it opposes the tangential velocity.
  const Vec3 v_t = v - m.n.dot(v) * m.n;
  EXPECT_LT(exact.dot(v_t), 0.0);
  EXPECT_NEAR(exact.normalized().dot(v_t.normalized()), -1.0, 1e-14);
}

TEST(Friction, ExactLawIsZeroWithoutSliding) {
  const ContactModel m = ContactModel::fromConfig();
  EXPECT_EQ(planner::model::frictionForceExact(m, 3.0, Vec3::Zero()), Vec3::Zero());
  // Pure normal motion has no tangential part either.
  EXPECT_EQ(planner::model::frictionForceExact(m, 3.0, Vec3(0, 0, -0.1)), Vec3::Zero());
}

TEST(Friction, ExactLawKeepsOnlyDampingWithoutPressure) {
  const ContactModel m = ContactModel::fromConfig();
  const Vec3 v_t(0.1, 0.0, 0.0);
  const Vec3 f = planner::model::frictionForceExact(m, -1.0, v_t);
  EXPECT_NEAR((f + m.k_d * v_t).norm(), 0.0, 1e-15);
}

// ---- smoothing ----------------------------------------------------------------------------

TEST(Smoothing, SmoothPositiveApproachesMaxOfForceAndZero) {
  const double eps = 0.05;
  // Softplus: eps ln 2 at zero, F + eps e^(-F/eps) above, eps e^(F/eps) below.
  EXPECT_NEAR(planner::model::smoothPositive(0.0, eps).value, eps * std::log(2.0), 1e-15);
  EXPECT_NEAR(planner::model::smoothPositive(5.0, eps).value, 5.0, 1e-12);
  EXPECT_NEAR(planner::model::smoothPositive(1.0, eps).value, 1.0 + eps * std::exp(-20.0), 1e-15);
  EXPECT_GT(planner::model::smoothPositive(-1.0, eps).value, 0.0);
  EXPECT_NEAR(planner::model::smoothPositive(-1.0, eps).value, eps * std::exp(-20.0), 1e-16);
  // No overflow or NaN far out on either side.
  EXPECT_EQ(planner::model::smoothPositive(-1e6, eps).value, 0.0);
  EXPECT_EQ(planner::model::smoothPositive(1e6, eps).value, 1e6);
}

TEST(Smoothing, SmoothedLawIsWithinOnePercentOfExactInTheWorkingRange) {
  // config/contact.hpp promises 1 % for F_n >= 0.5 N and |v_t| >= 0.01 m/s; checked on [0.5, 6] N x
  // [0.01, 0.2] m/s, on the whole vector (relative to the exact magnitude) and on the Coulomb
  // part alone, and for the stiffness and indentation.
  const ContactModel m = ContactModel::fromConfig();
  double worst_friction = 0.0, worst_coulomb = 0.0, worst_K = 0.0, worst_d = 0.0;
  for (double F_n = 0.5; F_n <= 6.0 + 1e-12; F_n += 0.1) {
    for (double speed = 0.01; speed <= 0.2 + 1e-12; speed += 0.005) {
      const Vec3 v_t = speed * Vec3(0.8, 0.6, 0.0);
      const Vec3 exact = planner::model::frictionForceExact(m, F_n, v_t);
      const Vec3 smooth = planner::model::frictionForce(m, F_n, v_t);
      worst_friction = std::max(worst_friction, (smooth - exact).norm() / exact.norm());
      const Vec3 coulomb_exact = exact + m.k_d * v_t;
      const Vec3 coulomb_smooth = smooth + m.k_d * v_t;
      worst_coulomb =
          std::max(worst_coulomb, (coulomb_smooth - coulomb_exact).norm() / coulomb_exact.norm());
    }
    const double K = hertz::stiffness(F_n, m.E_star, m.R);
    worst_K = std::max(worst_K, std::abs(planner::model::smoothedStiffness(m, F_n).K - K) / K);
    const double d = hertz::indentation(F_n, m.E_star, m.R);
    const double d_s =
        hertz::indentation(planner::model::smoothPositive(F_n, m.eps_F).value, m.E_star, m.R);
    worst_d = std::max(worst_d, std::abs(d_s - d) / d);
  }
  RecordProperty("worst_friction_relative_error", std::to_string(worst_friction));
  RecordProperty("worst_coulomb_relative_error", std::to_string(worst_coulomb));
  EXPECT_LE(worst_friction, 0.01);
  EXPECT_LE(worst_coulomb, 0.01);
  EXPECT_LE(worst_K, 0.01);
  EXPECT_LE(worst_d, 0.01);
  // The comparison is not vacuous: smoothing does change the law measurably.
  EXPECT_GT(worst_coulomb, 1e-3);
}

TEST(Smoothing, SmoothedLawConvergesToTheExactLawFarFromTheSingularities) {
  // At 20 N and 1 m/s the smoothing errors are ~1e-5, well below the size of the contact
  // radius correction (about 0.6 % here), so a wrong coefficient in it would show.
  const ContactModel m = tiltedModel();
  Vec3 e1, e2;
  tangentBasis(m.n, e1, e2);
  const Vec3 v_t = 0.6 * e1 + 0.8 * e2;
  const Vec3 coulomb_exact = planner::model::frictionForceExact(m, 20.0, v_t) + m.k_d * v_t;
  const Vec3 coulomb_smooth = planner::model::frictionForce(m, 20.0, v_t) + m.k_d * v_t;
  EXPECT_LT((coulomb_smooth - coulomb_exact).norm(), 5e-5 * coulomb_exact.norm());
  EXPECT_GT(std::abs(coulomb_exact.norm() - m.mu * 20.0), 2e-3 * m.mu * 20.0);
}

// ---- exact derivatives against central finite differences ---------------------------------

TEST(Derivatives, SmoothPositiveMatchesFiniteDifferences) {
  const double eps = config::contact::kForceEps;
  for (double F = -2.0; F <= 8.0; F += 0.0625) {
    const double h = 1e-6 * std::max(std::abs(F), 1.0);
    const Smoothed s = planner::model::smoothPositive(F, eps);
    const double d1 = (planner::model::smoothPositive(F + h, eps).value -
                       planner::model::smoothPositive(F - h, eps).value) /
                      (2.0 * h);
    const double d2 = (planner::model::smoothPositive(F + h, eps).d1 -
                       planner::model::smoothPositive(F - h, eps).d1) /
                      (2.0 * h);
    EXPECT_NEAR(s.d1, d1, 1e-6 * (std::abs(d1) + 1e-3)) << "F = " << F;
    EXPECT_NEAR(s.d2, d2, 1e-6 * (std::abs(d2) + 1e-3)) << "F = " << F;
  }
}

TEST(Derivatives, SmoothedStiffnessMatchesFiniteDifferences) {
  const ContactModel m = ContactModel::fromConfig();
  for (double F = -0.5; F <= 8.0; F += 0.0625) {
    const double h = 1e-6 * std::max(std::abs(F), 0.1);
    const Stiffness k = planner::model::smoothedStiffness(m, F);
    const double dK = (planner::model::smoothedStiffness(m, F + h).K -
                       planner::model::smoothedStiffness(m, F - h).K) /
                      (2.0 * h);
    EXPECT_NEAR(k.dK_dFn, dK, 1e-6 * (std::abs(dK) + 1.0)) << "F = " << F;
  }
}

void checkForceRateJacobians(const ContactModel& m, unsigned seed) {
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 200; ++trial) {
    const State s = randomState(m, rng);
    ForceRate out;
    planner::model::forceRate(m, s.v, s.a, s.F, out);
    auto rate = [&](const Vec3& v, const Vec3& a, const Vec3& F) {
      ForceRate r;
      planner::model::forceRate(m, v, a, F, r);
      return r.Fdot;
    };
    const Mat3 Jv = numericalJacobian([&](const Vec3& v) { return rate(v, s.a, s.F); }, s.v, 1e-3);
    const Mat3 Ja = numericalJacobian([&](const Vec3& a) { return rate(s.v, a, s.F); }, s.a, 1e-2);
    const Mat3 JF = numericalJacobian([&](const Vec3& F) { return rate(s.v, s.a, F); }, s.F, 0.1);
    EXPECT_TRUE(matricesClose(out.dFdot_dv, Jv, 1e-6)) << "dv, trial " << trial;
    EXPECT_TRUE(matricesClose(out.dFdot_da, Ja, 1e-6)) << "da, trial " << trial;
    EXPECT_TRUE(matricesClose(out.dFdot_dF, JF, 1e-6)) << "dF, trial " << trial;
  }
}

TEST(Derivatives, ForceRateJacobiansMatchFiniteDifferences) {
  checkForceRateJacobians(ContactModel::fromConfig(), 1u);
}

TEST(Derivatives, ForceRateJacobiansMatchFiniteDifferencesWithATiltedNormal) {
  checkForceRateJacobians(tiltedModel(), 2u);
}

TEST(Derivatives, ForceRateJacobiansMatchFiniteDifferencesAtSlowSliding) {
  // |v_t| of the order of eps_v, where the turning of the sliding direction dominates.
  const ContactModel m = tiltedModel();
  Vec3 e1, e2;
  tangentBasis(m.n, e1, e2);
  const Vec3 v = 2e-3 * e1 - 1e-3 * e2 - 0.01 * m.n;
  const Vec3 a = 0.5 * e2 + 0.2 * m.n;
  const Vec3 F = 2.0 * m.n + 0.4 * e1;
  ForceRate out;
  planner::model::forceRate(m, v, a, F, out);
  auto rate = [&](const Vec3& vv) {
    ForceRate r;
    planner::model::forceRate(m, vv, a, F, r);
    return r.Fdot;
  };
  EXPECT_TRUE(matricesClose(out.dFdot_dv, numericalJacobian(rate, v, 1e-3), 1e-6));
}

TEST(Derivatives, FrictionLawJacobiansMatchFiniteDifferences) {
  for (const ContactModel& m : {ContactModel::fromConfig(), tiltedModel()}) {
    std::mt19937 rng(4u);
    for (int trial = 0; trial < 200; ++trial) {
      const State s = randomState(m, rng);
      const double F_n = m.n.dot(s.F);
      const planner::model::FrictionLaw law = planner::model::frictionLaw(m, F_n, s.v);
      const Mat3 Jv = numericalJacobian(
          [&](const Vec3& v) { return planner::model::frictionLaw(m, F_n, v).Phi; }, s.v, 1e-3);
      EXPECT_TRUE(matricesClose(law.dPhi_dv, Jv, 1e-6)) << "trial " << trial;
      const double h = 1e-6 * std::max(std::abs(F_n), 0.1);
      const Vec3 dFn = (planner::model::frictionLaw(m, F_n + h, s.v).Phi -
                        planner::model::frictionLaw(m, F_n - h, s.v).Phi) /
                       (2.0 * h);
      EXPECT_LT((law.dPhi_dFn - dFn).norm(), 1e-6 * (dFn.norm() + 1.0)) << "trial " << trial;
    }
  }
}

TEST(Derivatives, CentripetalConstraintPartialsMatchFiniteDifferences) {
  const ContactModel m = tiltedModel();
  std::mt19937 rng(3u);
  std::uniform_real_distribution<double> meff(0.5, 5.0), kap(0.0, 50.0);
  for (int trial = 0; trial < 50; ++trial) {
    const State s = randomState(m, rng);
    const double me = meff(rng), k = kap(rng);
    const CentripetalConstraint c = planner::model::centripetalConstraint(m, me, s.v, k, s.F);
    auto g = [&](double mm, const Vec3& v, double kk, const Vec3& F) {
      return planner::model::centripetalConstraint(m, mm, v, kk, F).g;
    };
    const double hm = 1e-6 * me, hk = 1e-6 * std::max(k, 1.0);
    const double hv = 1e-6 * s.v.norm(), hF = 1e-6 * s.F.norm();
    const double dm = (g(me + hm, s.v, k, s.F) - g(me - hm, s.v, k, s.F)) / (2.0 * hm);
    const double dk = (g(me, s.v, k + hk, s.F) - g(me, s.v, k - hk, s.F)) / (2.0 * hk);
    EXPECT_NEAR(c.dg_dmeff, dm, 1e-6 * (std::abs(dm) + 1e-3));
    EXPECT_NEAR(c.dg_dkappa, dk, 1e-6 * (std::abs(dk) + 1e-3));
    for (int j = 0; j < 3; ++j) {
      const Vec3 ej = Vec3::Unit(j);
      const double dv = (g(me, s.v + hv * ej, k, s.F) - g(me, s.v - hv * ej, k, s.F)) / (2 * hv);
      const double dF = (g(me, s.v, k, s.F + hF * ej) - g(me, s.v, k, s.F - hF * ej)) / (2 * hF);
      EXPECT_NEAR(c.dg_dv[j], dv, 1e-6 * (c.dg_dv.norm() + 1e-3)) << "trial " << trial;
      EXPECT_NEAR(c.dg_dF[j], dF, 1e-6 * (c.dg_dF.norm() + 1e-3)) << "trial " << trial;
    }
  }
}

// ---- force dynamics and constraint values -------------------------------------------------

TEST(ForceRate, PressingRaisesTheNormalForceAtTheHertzStiffness) {
  const ContactModel m = tiltedModel();
  const double F_n = 3.0, press = 0.01;  // [N], [m/s] into the surface
  ForceRate out;
  planner::model::forceRate(m, -press * m.n, Vec3::Zero(), F_n * m.n, out);
  const double K = hertz::stiffness(F_n, m.E_star, m.R);
  EXPECT_NEAR(m.n.dot(out.Fdot), K * press, 0.01 * K * press);
  // No sliding, so the friction channel only scales with dF_n/dt along the (zero) direction.
  EXPECT_LT((out.Fdot - m.n.dot(out.Fdot) * m.n).norm(), 1e-12);
}

TEST(ForceRate, TangentialAccelerationRaisesDampingForceAgainstIt) {
  const ContactModel m = ContactModel::fromConfig();
  // Fast sliding along x: the Coulomb part barely changes (only the smoothed |u| = |v_t|/w
  // grows, by mu F_n eps_v^2 / w^3 per m/s^2, about 1e-5 k_d), so d/dt F_t = -k_d a_t.
  const Vec3 v(0.2, 0.0, 0.0), a(1.0, 0.0, 0.0), F(0.0, 0.0, 3.0);
  ForceRate out;
  planner::model::forceRate(m, v, a, F, out);
  EXPECT_NEAR(out.Fdot.x(), -m.k_d * 1.0, 1e-4 * m.k_d);
  EXPECT_NEAR(out.Fdot.z(), 0.0, 1e-12);
}

TEST(CentripetalConstraint, IsCentripetalForceMinusFrictionBound) {
  const ContactModel m = ContactModel::fromConfig();
  // |v_t| = 0.1 m/s (the normal part of v is ignored), kappa = 20 1/m, m_eff = 2 kg, F_n = 3 N.
  const CentripetalConstraint c = planner::model::centripetalConstraint(
      m, 2.0, Vec3(0.06, 0.08, -0.3), 20.0, Vec3(0.5, -0.2, 3.0));
  EXPECT_NEAR(c.g, 2.0 * 0.01 * 20.0 - m.mu * 3.0, 1e-14);
  EXPECT_NEAR(c.dg_dF.z(), -m.mu, 1e-15);
  EXPECT_EQ(c.dg_dv.z(), 0.0);
}

/// Prescribed indent-and-slide motion of the contact point relative to a tilted surface:
/// indentation d(t) takes the Hertz force 1 N -> 6 N -> 1 N over T, while the point runs on a
/// circle of radius rho with a speed varying in [0.03, 0.09] m/s.
struct IndentAndSlide {
  Vec3 n, e1, e2;
  double d1, d6;
  static constexpr double kT = 2.0;      // [s]
  static constexpr double kRho = 0.04;   // [m]
  static constexpr double kV0 = 0.06;    // [m/s]
  static constexpr double kA = 0.03;     // [m/s]
  static constexpr double kOmega = 3.0;  // [rad/s]

  double d(double t) const {
    return d1 + (d6 - d1) * 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * t / kT));
  }
  void motion(double t, Vec3& v, Vec3& a) const {
    const double w = 2.0 * std::numbers::pi / kT;
    const double dd = (d6 - d1) * 0.5 * w * std::sin(w * t);
    const double ddd = (d6 - d1) * 0.5 * w * w * std::cos(w * t);
    const double th = (kV0 * t + kA * (1.0 - std::cos(kOmega * t)) / kOmega) / kRho;
    const double thd = (kV0 + kA * std::sin(kOmega * t)) / kRho;
    const double thdd = kA * kOmega * std::cos(kOmega * t) / kRho;
    const Vec3 tangent = -std::sin(th) * e1 + std::cos(th) * e2;
    const Vec3 radial = std::cos(th) * e1 + std::sin(th) * e2;
    v = kRho * thd * tangent - dd * n;  // d grows as the point moves into the surface
    a = kRho * thdd * tangent - kRho * thd * thd * radial - ddd * n;
  }
};

TEST(ForceDynamics, IntegratingAlongIndentAndSlideTracksHertzAndTheExactFrictionLaw) {
  const ContactModel m = tiltedModel();
  IndentAndSlide path;
  path.n = m.n;
  tangentBasis(m.n, path.e1, path.e2);
  path.d1 = hertz::indentation(1.0, m.E_star, m.R);
  path.d6 = hertz::indentation(6.0, m.E_star, m.R);

  auto rate = [&](double t, const Vec3& F) {
    Vec3 v, a;
    path.motion(t, v, a);
    ForceRate r;
    planner::model::forceRate(m, v, a, F, r);
    return Vec3(r.Fdot);
  };
  auto tangential = [&](const Vec3& x) { return Vec3(x - m.n.dot(x) * m.n); };

  Vec3 v0, a0;
  path.motion(0.0, v0, a0);
  const double F_n0 = hertz::normalForce(path.d(0.0), m.E_star, m.R);
  Vec3 F = F_n0 * m.n + planner::model::frictionForce(m, F_n0, tangential(v0));

  const double dt = 1e-4;
  const int steps = static_cast<int>(std::lround(IndentAndSlide::kT / dt));
  double worst_normal = 0.0, worst_friction = 0.0, max_F_n = 0.0, min_speed = 1.0;
  for (int i = 0; i <= steps; ++i) {
    const double t = i * dt;
    Vec3 v, a;
    path.motion(t, v, a);
    const double F_n = m.n.dot(F);
    const double F_hertz = hertz::normalForce(path.d(t), m.E_star, m.R);
    const Vec3 F_exact = planner::model::frictionForceExact(m, F_n, tangential(v));
    worst_normal = std::max(worst_normal, std::abs(F_n - F_hertz) / F_hertz);
    worst_friction = std::max(worst_friction, (tangential(F) - F_exact).norm() / F_exact.norm());
    max_F_n = std::max(max_F_n, F_n);
    min_speed = std::min(min_speed, tangential(v).norm());
    if (i == steps) break;
    const Vec3 k1 = rate(t, F);
    const Vec3 k2 = rate(t + 0.5 * dt, F + 0.5 * dt * k1);
    const Vec3 k3 = rate(t + 0.5 * dt, F + 0.5 * dt * k2);
    const Vec3 k4 = rate(t + dt, F + dt * k3);
    F += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  EXPECT_LE(worst_normal, 0.01);
  EXPECT_LE(worst_friction, 0.01);
  // The run covered what it claims: up to 6 N, back to 1 N, always sliding at >= 0.02 m/s.
  EXPECT_NEAR(max_F_n, 6.0, 0.06);
  EXPECT_NEAR(m.n.dot(F), 1.0, 0.01);
  EXPECT_GE(min_speed, 0.02);
}

// ---- real-time properties -----------------------------------------------------------------

TEST(ContactModel, AllocatesNothing) {
  const ContactModel m = tiltedModel();
  const Vec3 v(0.05, -0.02, -0.01), a(0.3, 0.1, 0.0), F(0.2, 0.1, 3.0);
  ForceRate out;
  double sink = 0.0;
  const auto count = test_support::allocationsDuring([&] {
    const ContactModel c = ContactModel::fromConfig();
    const Smoothed s = planner::model::smoothPositive(2.0, c.eps_F);
    const Stiffness k = planner::model::smoothedStiffness(m, 2.0);
    const Vec3 f1 = planner::model::frictionForceExact(m, 2.0, v);
    const Vec3 f2 = planner::model::frictionForce(m, 2.0, v);
    planner::model::forceRate(m, v, a, F, out);
    const CentripetalConstraint g = planner::model::centripetalConstraint(m, 2.0, v, 10.0, F);
    sink = s.value + k.K + f1.x() + f2.x() + out.Fdot.x() + out.dFdot_dv(0, 0) + g.g;
  });
  EXPECT_EQ(count, 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(ContactModel, NanVelocityGivesNonFiniteForceRateWithoutCrashing) {
  const ContactModel m = ContactModel::fromConfig();
  const double nan = std::nan("");
  ForceRate out;
  planner::model::forceRate(m, Vec3(nan, 0.0, 0.0), Vec3::Zero(), Vec3(0, 0, 3.0), out);
  EXPECT_FALSE(out.Fdot.allFinite());
  planner::model::forceRate(m, Vec3(0.0, 0.0, nan), Vec3::Zero(), Vec3(0, 0, 3.0), out);
  EXPECT_FALSE(out.Fdot.allFinite());
  EXPECT_FALSE(std::isfinite(planner::model::smoothPositive(nan, 0.05).value));
}

TEST(ContactModel, IndentationOfANegativeForceIsZero) {
  const ContactModel m = ContactModel::fromConfig();
  EXPECT_EQ(hertz::indentation(-3.0, m.E_star, m.R), 0.0);
}

}  // namespace
