// The projection block: the boxes and the contact cone give feasible, idempotent, nearest
// points. Nearest is checked independently: by the variational inequality of a convex set
// against many random feasible points, and by brute force on a case reduced to two dimensions.

#include "planner/ocp/projection.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "tests/support/no_alloc.hpp"
#include "tests/support/random_state.hpp"

namespace {

using namespace planner;
using model::kNq;
using ocp::ContactCone;
using ocp::ProjectionStatus;
using ocp::Vec3;
using ocp::VecQ;

struct Fixture {
  model::CoupledModel m = model::CoupledModel::fromConfig();
  model::CoupledData d{m};
  ocp::Bounds b = ocp::Bounds::fromRobot(m.robot);
  test_support::RandomStates rnd{m.robot, 61};

  ContactCone cone(double kappa) {
    const Vec3 t = rnd.vec3(-1, 1);
    const Vec3& n = m.contact.n;
    const Vec3 e = (t - t.dot(n) * n).normalized();
    ContactCone c;
    EXPECT_EQ(ContactCone::at(m, d, 0.5 * rnd.q(), e, kappa, c), model::ModelStatus::kOk);
    return c;
  }
};

TEST(BoxProjection, ClampsEachComponentAndIsIdempotent) {
  Fixture f;
  for (int s = 0; s < 100; ++s) {
    const VecQ q = 2.0 * f.rnd.q();
    const VecQ p = ocp::projectPositions(f.b, q);
    for (int i = 0; i < kNq; ++i) {
      EXPECT_GE(p[i], f.b.q_min[i]);
      EXPECT_LE(p[i], f.b.q_max[i]);
      // Nearest point of a box: unchanged inside, on the violated face outside.
      EXPECT_EQ(p[i], q[i] < f.b.q_min[i]   ? f.b.q_min[i]
                      : q[i] > f.b.q_max[i] ? f.b.q_max[i]
                                            : q[i]);
    }
    EXPECT_EQ(ocp::projectPositions(f.b, p), p);
    const VecQ v = ocp::projectVelocities(f.b, 2.0 * f.rnd.qd());
    EXPECT_TRUE((v.cwiseAbs().array() <= f.b.qd_max.array()).all());
    EXPECT_EQ(ocp::projectVelocities(f.b, v), v);
    const model::VecU u = ocp::projectTorques(f.b, f.rnd.uniformVec(-500, 500));
    EXPECT_TRUE((u.cwiseAbs().array() <= f.b.tau_max.array()).all());
    EXPECT_EQ(ocp::projectTorques(f.b, u), u);
  }
}

TEST(BoxProjection, ClampsTheNormalForceAndKeepsTheTangentialPart) {
  Fixture f;
  const Vec3& n = f.m.contact.n;
  const Vec3 F(0.3, -0.2, 40.0);
  const Vec3 p = ocp::projectForce(f.b, n, F);
  EXPECT_NEAR(n.dot(p), f.b.F_n_max, 1e-12);
  EXPECT_NEAR((p - n.dot(p) * n - (F - n.dot(F) * n)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(n.dot(ocp::projectForce(f.b, n, Vec3(0, 0, -3))), f.b.F_n_min, 1e-12);
  EXPECT_EQ(ocp::projectForce(f.b, n, p), p);
}

TEST(ContactProjection, ProjectsOntoTheBoundaryAndIsIdempotent) {
  Fixture f;
  for (int s = 0; s < 50; ++s) {
    const ContactCone cone = f.cone(f.rnd.uniform(1, 60));
    VecQ qd = 3.0 * f.rnd.qd();
    Vec3 F = f.rnd.vec3(-1, 1) + f.rnd.uniform(0.5, 4) * cone.n;
    const bool was_feasible = cone.value(qd, F) <= 0;
    const VecQ qd0 = qd;
    const Vec3 F0 = F;
    ASSERT_EQ(ocp::projectContact(cone, qd, F), ProjectionStatus::kOk);
    EXPECT_LE(cone.value(qd, F), 1e-9 * (1 + F0.norm()));
    if (!was_feasible) {
      EXPECT_NEAR(cone.value(qd, F), 0.0, 1e-9 * (1 + F0.norm()));
    }
    // The tangential force is never changed.
    EXPECT_LT(((F - F0) - cone.n.dot(F - F0) * cone.n).norm(), 1e-12);
    VecQ qd2 = qd;
    Vec3 F2 = F;
    ASSERT_EQ(ocp::projectContact(cone, qd2, F2), ProjectionStatus::kOk);
    EXPECT_LT((qd2 - qd).norm() + (F2 - F).norm(), 1e-9 * (1 + qd0.norm()));
  }
}

TEST(ContactProjection, IsTheNearestPointByTheVariationalInequality) {
  // For a closed convex set C, p = proj(x0) iff (x0 - p).(z - p) <= 0 for every z in C.
  Fixture f;
  for (int s = 0; s < 20; ++s) {
    const ContactCone cone = f.cone(f.rnd.uniform(5, 60));
    VecQ qd = 3.0 * f.rnd.qd();
    Vec3 F = f.rnd.uniform(0.5, 2) * cone.n;
    const VecQ qd0 = qd;
    const Vec3 F0 = F;
    ASSERT_EQ(ocp::projectContact(cone, qd, F), ProjectionStatus::kOk);
    double worst = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < 2000; ++k) {
      // A random feasible point: any velocity, a normal force at or above its cone bound.
      const VecQ qz = qd + 0.3 * f.rnd.qd();
      const double bound = (cone.B * qz).squaredNorm() / cone.mu;
      const Vec3 Fz = F + (bound + f.rnd.uniform(0, 0.5) - cone.n.dot(F)) * cone.n;
      worst = std::max(worst, (qd0 - qd).dot(qz - qd) + (F0 - F).dot(Fz - F));
    }
    EXPECT_LE(worst, 1e-9) << "sample " << s;
  }
}

TEST(ContactProjection, MatchesABruteForceSearchInTwoDimensions) {
  // B with a single non-zero entry makes the cone |b y|^2 <= mu s in the plane (y, s) of one
  // joint speed and the normal force; its boundary is s = b^2 y^2 / mu, searched densely.
  ContactCone cone;
  cone.B.setZero();
  cone.B(0, 2) = 0.8;
  cone.n = Vec3::UnitZ();
  cone.mu = 0.45;
  for (double y0 : {-3.0, -1.0, 0.5, 2.0}) {
    for (double s0 : {-1.0, 0.2, 1.0}) {
      VecQ qd = VecQ::Zero();
      qd[2] = y0;
      Vec3 F(0.1, 0.2, s0);
      if (cone.value(qd, F) <= 0) continue;
      ASSERT_EQ(ocp::projectContact(cone, qd, F), ProjectionStatus::kOk);
      const double got = std::hypot(qd[2] - y0, F.z() - s0);
      double best = std::numeric_limits<double>::infinity();
      for (int k = -400000; k <= 400000; ++k) {
        const double y = 1e-5 * k;
        const double s = 0.64 * y * y / 0.45;
        best = std::min(best, std::hypot(y - y0, s - s0));
      }
      EXPECT_NEAR(got, best, 1e-6) << "y0 " << y0 << " s0 " << s0;
      EXPECT_EQ(F.x(), 0.1);
      for (int i = 0; i < kNq; ++i) {
        if (i != 2) {
          EXPECT_EQ(qd[i], 0.0);
        }
      }
    }
  }
}

TEST(ContactProjection, AllocatesNothingAndRejectsNonFiniteInput) {
  Fixture f;
  const ContactCone cone = f.cone(20);
  VecQ qd = 3.0 * f.rnd.qd();
  Vec3 F = 0.5 * cone.n;
  ProjectionStatus st = ProjectionStatus::kNonFinite;
  EXPECT_EQ(test_support::allocationsDuring([&] { st = ocp::projectContact(cone, qd, F); }), 0u);
  EXPECT_EQ(st, ProjectionStatus::kOk);
  VecQ bad = qd;
  bad[1] = std::numeric_limits<double>::quiet_NaN();
  const Vec3 F_before = F;
  EXPECT_EQ(ocp::projectContact(cone, bad, F), ProjectionStatus::kNonFinite);
  EXPECT_EQ(F, F_before);
  ContactCone out = cone;
  EXPECT_EQ(ContactCone::at(f.m, f.d, f.rnd.q(), cone.n.cross(Vec3::UnitX()).normalized(),
                            std::numeric_limits<double>::infinity(), out),
            model::ModelStatus::kNonFinite);
}

}  // namespace
