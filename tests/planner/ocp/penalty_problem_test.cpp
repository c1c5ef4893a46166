// The penalty baseline: its gradient against five-point finite differences of its own value
// where every kind of penalty is active, the violation measure against hand-computed cases,
// and on the arm with a binding velocity box, iLQR on the penalised cost violates far less than
// on the plain cost (without allocating).

#include "planner/ocp/penalty_problem.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "tests/support/no_alloc.hpp"
#include "tools/reference/arm_task.hpp"

namespace {

using namespace planner;
using reference_task::kN;

struct PenaltyTest : ::testing::Test {
  reference_task::ArmTask task;
  ocp::Bounds b = ocp::Bounds::fromRobot(task.m.robot);

  std::unique_ptr<ocp::PenaltyProblem<kN>> make(ocp::ArmProblem<kN>& base,
                                                const model::CoupledModel& m,
                                                const ocp::Bounds& bounds) {
    auto p = std::make_unique<ocp::PenaltyProblem<kN>>(base, m, bounds);
    for (std::size_t k = 0; k <= static_cast<std::size_t>(kN); ++k) {
      p->path_normal[k] = task.ref[k].path.normal;
      p->kappa[k] = task.ref[k].path.kappa;
    }
    return p;
  }
};

TEST_F(PenaltyTest, GradientMatchesFiniteDifferencesWithEveryPenaltyActive) {
  auto p = make(*task.problem, task.m, b);
  model::VecX x = task.guess.x[0];
  model::positions(x)[1] = b.q_max[1] + 0.01;     // joint above its limit
  model::velocities(x)[2] = -b.qd_max[2] - 0.05;  // velocity below its limit
  model::velocities(x)[0] = 0.8;                  // fast: the contact constraint is violated
  model::force(x)[2] = b.F_n_max + 0.5;           // normal force above its band
  model::VecU u = task.hold;
  u[6] = b.tau_max[6] + 1.0;  // torque above its limit
  ocp::KnotViolation v;
  model::CoupledData d(task.m);
  ASSERT_TRUE(
      ocp::knotViolation(task.m, d, b, x, &u, task.ref[5].path.normal, task.ref[5].path.kappa, v));
  EXPECT_NEAR(v.joint, 0.01, 1e-12);
  EXPECT_NEAR(v.velocity, 0.05, 1e-12);
  EXPECT_NEAR(v.torque, 1.0, 1e-12);
  EXPECT_NEAR(v.force, 0.5, 1e-12);
  ASSERT_GT(v.contact, 0.0);

  ocp::PenaltyProblem<kN>::Derivs dv;
  ASSERT_TRUE(p->stageCost(5, x, u, dv, true));
  auto value = [&](const model::VecX& xx, const model::VecU& uu) {
    ocp::PenaltyProblem<kN>::Derivs t;
    EXPECT_TRUE(p->stageCost(5, xx, uu, t, false));
    return t.value;
  };
  const double h = 1e-4;  // the value is ~1e6: rounding noise ~1e-16 x 1e6 / h
  // Fourth-order central difference of s -> f(s h).
  auto derivative = [h](auto f) { return (-f(2) + 8 * f(1) - 8 * f(-1) + f(-2)) / (12 * h); };
  for (int i = 0; i < model::kNx; ++i) {
    const double fd = derivative([&](double s) {
      model::VecX y = x;
      y[i] += s * h;
      return value(y, u);
    });
    EXPECT_NEAR(dv.lx[i], fd, 1e-5 * (1 + std::abs(fd))) << "x " << i;
  }
  for (int i = 0; i < model::kNu; ++i) {
    const double fd = derivative([&](double s) {
      model::VecU w = u;
      w[i] += s * h;
      return value(x, w);
    });
    EXPECT_NEAR(dv.lu[i], fd, 1e-5 * (1 + std::abs(fd))) << "u " << i;
  }
}

TEST_F(PenaltyTest, PenalisedIlqrViolatesABindingVelocityBoxFarLess) {
  auto plain = task.guess;
  solver::SolveInfo info;
  task.solver->settings().max_iterations = 100;
  (void)task.solver->solve(*task.problem, plain, info, [] { return false; });
  double fastest = 0;
  for (const auto& x : plain.x)
    fastest = std::max(fastest, model::velocities(x).cwiseAbs().maxCoeff());
  ocp::Bounds slow = b;
  slow.qd_max.setConstant(0.6 * fastest);
  auto p = make(*task.problem, task.m, slow);
  auto penalised = task.guess;
  solver::SolverStatus st{};
  EXPECT_EQ(test_support::allocationsDuring(
                [&] { st = task.solver->solve(*p, penalised, info, [] { return false; }); }),
            0u);
  EXPECT_NE(st, solver::SolverStatus::kNonFinite);
  model::CoupledData d(task.m);
  double worst_plain = 0, worst_penalised = 0;
  for (std::size_t k = 1; k <= static_cast<std::size_t>(kN); ++k) {
    ocp::KnotViolation v;
    ASSERT_TRUE(ocp::knotViolation(task.m, d, slow, plain.x[k], nullptr, task.ref[k].path.normal,
                                   task.ref[k].path.kappa, v));
    worst_plain = std::max(worst_plain, v.max());
    ASSERT_TRUE(ocp::knotViolation(task.m, d, slow, penalised.x[k], nullptr,
                                   task.ref[k].path.normal, task.ref[k].path.kappa, v));
    worst_penalised = std::max(worst_penalised, v.max());
  }
  EXPECT_GT(worst_plain, 0.3 * fastest);
  EXPECT_LT(worst_penalised, 0.1 * worst_plain);
}

}  // namespace
