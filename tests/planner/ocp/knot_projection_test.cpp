// The knot projection of the ADMM: lambda = (qd, F) onto velocity box x force band x contact
// cone. Checked without the code's own algebra: the output is feasible, projecting it again
// changes nothing, and it is the nearest point by the variational inequality of convex sets,
// (lambda0 - p).(w - p) <= 0 for every feasible w (sampled by rejection).

#include "planner/ocp/knot_projection.hpp"

#include <gtest/gtest.h>

#include <random>

#include "config/task.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using namespace planner;
using ocp::VecL;

struct KnotProjection : ::testing::Test {
  model::CoupledModel m = model::CoupledModel::fromConfig();
  model::CoupledData d{m};
  ocp::Bounds b = ocp::Bounds::fromRobot(m.robot);
  ocp::ContactCone cone{};
  std::mt19937 g{11};

  void SetUp() override {
    const model::VecQ q = Eigen::Map<const model::VecQ>(config::task::kNominalPosture.data());
    // A tight cone (curvature 20 /m) so that it binds at moderate speeds.
    ASSERT_EQ(ocp::ContactCone::at(m, d, q, model::Vec3(0, 1, 0), 20.0, cone),
              model::ModelStatus::kOk);
    b.qd_max.setConstant(0.5);
  }
  bool feasible(const VecL& l, double tol) const {
    const model::VecQ qd = l.head<model::kNq>();
    const model::Vec3 F = l.tail<3>();
    const double F_n = m.contact.n.dot(F);
    return (qd.cwiseAbs() - b.qd_max).maxCoeff() <= tol && F_n >= b.F_n_min - tol &&
           F_n <= b.F_n_max + tol && cone.value(qd, F) <= tol;
  }
  VecL randomPoint(double speed, double force) {
    std::uniform_real_distribution<double> u(-1, 1);
    VecL l;
    for (int i = 0; i < model::kNq; ++i) l[i] = speed * u(g);
    for (int i = 0; i < 3; ++i) l[model::kNq + i] = force * u(g);
    return l;
  }
};

TEST_F(KnotProjection, FeasibleIdempotentAndNearestByTheVariationalInequality) {
  int cone_cases = 0, both_cases = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const VecL l0 = randomPoint(1.0, 20.0);
    VecL p = l0;
    int iterations = 0;
    ASSERT_EQ(ocp::projectLambda(b, cone, p, iterations), ocp::ProjectionStatus::kOk);
    ASSERT_TRUE(feasible(p, 1e-7)) << "trial " << trial;
    const bool on_cone = iterations > 0;
    const bool on_box = ((p.head<model::kNq>().cwiseAbs() - b.qd_max).array() >= -1e-12).any();
    cone_cases += on_cone;
    both_cases += on_cone && on_box;
    VecL again = p;
    ASSERT_EQ(ocp::projectLambda(b, cone, again, iterations), ocp::ProjectionStatus::kOk);
    EXPECT_LT((again - p).norm(), 1e-7 * (1 + p.norm()));
    // Nearest point: no feasible w makes an acute angle with l0 - p. w are feasible points
    // around p (small and large perturbations), found by rejection.
    int checked = 0;
    for (int s = 0; s < 4000 && checked < 200; ++s) {
      const double scale = (s % 2 == 0) ? 0.05 : 1.0;
      const VecL w = p + randomPoint(scale, 10 * scale);
      if (!feasible(w, 0.0)) continue;
      ++checked;
      EXPECT_LE((l0 - p).dot(w - p), 1e-6 * (1 + (l0 - p).norm() * (w - p).norm()))
          << "trial " << trial;
    }
    EXPECT_GT(checked, 0);
  }
  EXPECT_GT(cone_cases, 50) << "the cone binds";
  EXPECT_GT(both_cases, 10) << "the velocity box and the cone bind together";
}

TEST_F(KnotProjection, FeasiblePointsAreUntouched) {
  VecL l = VecL::Zero();
  l[model::kNq + 2] = 3.0;  // at rest, pressing 3 N
  VecL p = l;
  int iterations = -1;
  ASSERT_EQ(ocp::projectLambda(b, cone, p, iterations), ocp::ProjectionStatus::kOk);
  EXPECT_EQ(p, l);
}

TEST_F(KnotProjection, NonFiniteInputIsReported) {
  VecL l = VecL::Zero();
  l[3] = std::nan("");
  int iterations = 0;
  EXPECT_EQ(ocp::projectLambda(b, cone, l, iterations), ocp::ProjectionStatus::kNonFinite);
}

TEST_F(KnotProjection, ArmProjectorClampsJointsAndTorquesAndDoesNotAllocate) {
  auto proj = std::make_unique<ocp::ArmProjector<3>>(m, b);
  for (int k = 0; k <= 3; ++k) {
    proj->path_normal[static_cast<std::size_t>(k)] = model::Vec3(0, 1, 0);
    proj->kappa[static_cast<std::size_t>(k)] = 20.0;
  }
  model::VecQ q = b.q_max + model::VecQ::Constant(0.1);
  VecL l = randomPoint(2.0, 20.0);
  model::VecU u = b.tau_max * 2.0;
  ocp::ProjectionStatus s{}, su{};
  EXPECT_EQ(test_support::allocationsDuring([&] {
              s = proj->project(1, q, l);
              su = proj->projectControl(1, u);
            }),
            0u);
  EXPECT_EQ(s, ocp::ProjectionStatus::kOk);
  EXPECT_EQ(su, ocp::ProjectionStatus::kOk);
  EXPECT_EQ(q, b.q_max);
  EXPECT_EQ(u, b.tau_max);
  EXPECT_FALSE(proj->initialStateFeasible(b.q_max + model::VecQ::Constant(0.1), VecL::Zero()));
  EXPECT_TRUE(proj->initialStateFeasible(b.q_max, VecL::Zero()));
}

}  // namespace
