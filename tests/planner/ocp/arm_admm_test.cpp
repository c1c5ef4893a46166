// The ADMM on the arm task (the 3 N circle of tools/reference/arm_task.hpp): every variant
// converges from the cold start and lowers the Formulation-1 cost; with a velocity box that the
// unconstrained optimum (plain iLQR on the same cost) exceeds, the consensus variant's projected
// copies satisfy every limit and its dynamic trajectory keeps within the primal residual of
// them; bad input leaves the previous solution intact; a warm MPC solve does not allocate.

#include "planner/ocp/arm_admm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "planner/model/contact_constraint.hpp"
#include "tests/support/no_alloc.hpp"
#include "tools/reference/arm_task.hpp"

namespace {

using namespace planner;
using reference_task::kN;
using Admm = ocp::ArmAdmm<kN>;
using solver::AdmmStatus;
using solver::AdmmVariant;

std::array<model::VecU, kN + 1> nominal(const model::VecU& hold) {
  std::array<model::VecU, kN + 1> u;
  u.fill(hold);
  return u;
}

double fullCost(ocp::ArmProblem<kN>& p, const Admm::Traj& t) {
  const double c = p.trajectoryCost(t);
  EXPECT_TRUE(std::isfinite(c));
  return c;
}

double maxSpeed(const Admm::Traj& t) {
  double v = 0;
  for (const auto& x : t.x) v = std::max(v, model::velocities(x).cwiseAbs().maxCoeff());
  return v;
}

struct ArmAdmmTest : ::testing::Test {
  reference_task::ArmTask task;
  std::unique_ptr<Admm> admm;

  void make(const model::CoupledModel& m, const solver::AdmmSettings& s = {}) {
    admm = std::make_unique<Admm>(m, ocp::CostWeights::fromConfig(), s);
    ASSERT_EQ(admm->setReference(task.ref, nominal(task.hold)), reference::ReferenceStatus::kOk);
    ASSERT_TRUE(admm->initialize(task.guess));
  }
};

class EveryVariant : public ArmAdmmTest, public ::testing::WithParamInterface<AdmmVariant> {};

TEST_P(EveryVariant, ReachesThePrimalToleranceWithinItsCapsAndLowersTheCost) {
  ASSERT_TRUE(task.ok);
  make(task.m);
  const double initial = fullCost(admm->fullProblem(), admm->solver().state().traj);
  solver::AdmmInfo info;
  const AdmmStatus st = admm->solve(GetParam(), task.guess.x[0], info, [] { return false; });
  EXPECT_TRUE(st == AdmmStatus::kConverged || st == AdmmStatus::kMaxIterations)
      << static_cast<int>(st);
  EXPECT_LE(info.primal, config::admm::kPrimalTolerance);
  EXPECT_LT(info.dual, 0.1) << "the copies have nearly stopped moving";
  const double final_cost = fullCost(admm->fullProblem(), admm->solver().state().traj);
  EXPECT_LT(final_cost, 0.05 * initial) << "from " << initial;
}

INSTANTIATE_TEST_SUITE_P(Variants, EveryVariant,
                         ::testing::Values(AdmmVariant::k3Consensus, AdmmVariant::k3Sequential,
                                           AdmmVariant::k2Sequential));

TEST_F(ArmAdmmTest, ConsensusKeepsABindingVelocityLimit) {
  // Plain iLQR on the same cost (no limits) moves the joints faster than the box allows.
  auto traj = task.guess;
  solver::SolveInfo si;
  task.solver->settings().max_iterations = 100;
  (void)task.solver->solve(*task.problem, traj, si, [] { return false; });
  const double unconstrained = maxSpeed(traj);
  const double kLimit = 0.6 * unconstrained;  // [rad/s]
  ASSERT_GT(unconstrained, 0.01) << "the task moves the joints";

  model::CoupledModel slow = task.m;
  slow.robot.qd_max.setConstant(kLimit);
  make(slow);
  solver::AdmmInfo info;
  const AdmmStatus st =
      admm->solve(AdmmVariant::k3Consensus, task.guess.x[0], info, [] { return false; });
  EXPECT_TRUE(st == AdmmStatus::kConverged || st == AdmmStatus::kMaxIterations);
  EXPECT_LE(info.primal, config::admm::kPrimalTolerance);
  const auto& s = admm->solver().state();
  const ocp::Bounds b = ocp::Bounds::fromRobot(slow.robot);
  model::CoupledData d(slow);
  for (std::size_t k = 1; k <= static_cast<std::size_t>(kN); ++k) {
    // The projected copies are feasible: joint, velocity, force and contact limits.
    EXPECT_TRUE((s.q_bar[k].array() >= b.q_min.array()).all() &&
                (s.q_bar[k].array() <= b.q_max.array()).all());
    EXPECT_LE(s.l_bar[k].head<model::kNq>().cwiseAbs().maxCoeff(), kLimit + 1e-12);
    model::VecX bar;
    bar.head<model::kNq>() = s.q_bar[k];
    bar.tail<model::kNq + model::kNf>() = s.l_bar[k];
    model::ContactConstraintValue c;
    ASSERT_EQ(
        model::contactConstraint(slow, d, bar, task.ref[k].path.normal, task.ref[k].path.kappa, c),
        model::ModelStatus::kOk);
    EXPECT_LE(c.g, 1e-9);
    const double F_n = slow.contact.n.dot(s.l_bar[k].tail<3>());
    EXPECT_GE(F_n, b.F_n_min - 1e-12);
    EXPECT_LE(F_n, b.F_n_max + 1e-12);
  }
  for (std::size_t k = 0; k < static_cast<std::size_t>(kN); ++k) {
    EXPECT_LE((s.u_bar[k].cwiseAbs() - b.tau_max).maxCoeff(), 0.0);
  }
  // The dynamic trajectory stays within the largest consistency violation of its copies.
  EXPECT_LE(maxSpeed(s.traj), kLimit + info.primal_max + 1e-9);
  EXPECT_LT(info.primal_max, 0.1 * kLimit);
}

TEST_F(ArmAdmmTest, BadInputLeavesThePreviousSolution) {
  make(task.m);
  solver::AdmmInfo info;
  const auto never = [] { return false; };
  // Before initialise: refused.
  {
    Admm fresh(task.m, ocp::CostWeights::fromConfig());
    EXPECT_EQ(fresh.solve(AdmmVariant::k3Consensus, task.guess.x[0], info, never),
              AdmmStatus::kNotInitialized);
  }
  const auto before = admm->solver().state().traj;
  model::VecX x0 = task.guess.x[0];
  x0[3] = std::nan("");
  EXPECT_EQ(admm->solve(AdmmVariant::k3Consensus, x0, info, never), AdmmStatus::kNonFinite);
  x0 = task.guess.x[0];
  model::positions(x0)[1] = task.m.robot.q_max[1] + 0.1;
  EXPECT_EQ(admm->solve(AdmmVariant::k3Consensus, x0, info, never),
            AdmmStatus::kInfeasibleInitialState);
  auto ref = task.ref;
  ref[10].path.p.x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(admm->setReference(ref, nominal(task.hold)), reference::ReferenceStatus::kNonFinite);
  ref = task.ref;
  ref[10].path.p = model::Vec3(3.0, 0.0, 0.5);  // beyond the arm's reach
  ASSERT_EQ(admm->setReference(ref, nominal(task.hold)), reference::ReferenceStatus::kOk);
  for (const AdmmVariant v : {AdmmVariant::k3Consensus, AdmmVariant::k3Sequential}) {
    EXPECT_EQ(admm->solve(v, task.guess.x[0], info, never), AdmmStatus::kUnreachable);
  }
  const auto& after = admm->solver().state().traj;
  for (std::size_t k = 0; k < static_cast<std::size_t>(kN); ++k) {
    EXPECT_EQ(after.u[k], before.u[k]);
    EXPECT_EQ(after.x[k + 1], before.x[k + 1]);
  }
}

TEST_F(ArmAdmmTest, WarmMpcSolveDoesNotAllocate) {
  make(task.m);
  solver::AdmmInfo info;
  (void)admm->solve(AdmmVariant::k3Consensus, task.guess.x[0], info, [] { return false; });
  admm->solver().settings() = solver::AdmmSettings::mpc();
  const model::VecX x1 = admm->solver().state().traj.x[1];
  AdmmStatus st{};
  EXPECT_EQ(test_support::allocationsDuring([&] {
              admm->solver().shift(1);
              st = admm->solve(AdmmVariant::k3Consensus, x1, info, [] { return false; });
            }),
            0u);
  EXPECT_TRUE(st == AdmmStatus::kConverged || st == AdmmStatus::kMaxIterations);
  EXPECT_LE(info.primal, config::admm::kPrimalTolerance);
}

}  // namespace
