// The IK block on the arm: random reachable contact points with the tool normal to the pad are
// reached to 1e-5 m, and the posture is kept in the task's null space (checked against the
// constrained optimum's first-order condition with an SVD null-space basis, an independent
// computation); out-of-reach and non-finite targets leave the previous solution intact; no
// allocation.

#include "planner/solver/differential_ik.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <memory>
#include <random>

#include "config/task.hpp"
#include "planner/model/kinematics.hpp"
#include "planner/ocp/pose_residual.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using namespace planner;
constexpr int kN = 4;
using Ik = solver::DifferentialIk<model::kNq, 6, kN>;
using Knots = Ik::Knots;

struct IkFixture : ::testing::Test {
  model::CoupledModel m = model::CoupledModel::fromConfig();
  ocp::ArmKinematics<kN> kin{m, ocp::CostWeights::fromConfig()};
  std::unique_ptr<Ik> ik = std::make_unique<Ik>();
  model::VecQ nominal = Eigen::Map<const model::VecQ>(config::task::kNominalPosture.data());

  IkFixture() { ik->settings().max_iterations = 200; }
};

TEST_F(IkFixture, ReachesRandomReachablePosesAndKeepsThePostureInTheNullSpace) {
  std::mt19937 g(7);
  std::uniform_real_distribution<double> dx(-0.08, 0.08), dz(0.0, 0.08), dq(-0.3, 0.3);
  Knots z, q;
  const model::Vec3 centre = m.contact.p_s;
  for (int k = 0; k <= kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    kin.targets[i] = centre + model::Vec3(dx(g), dx(g), dz(g));
    for (int j = 0; j < model::kNq; ++j) z[i][j] = nominal[j] + dq(g);
    q[i] = nominal;
  }
  solver::IkInfo info;
  const double rho = 1e-4;  // a posture pull far below the task weights
  ASSERT_EQ(ik->solve(kin, z, rho, q, info), solver::IkStatus::kConverged);
  EXPECT_LT(info.max_task_error, 1e-5);
  model::RobotData d(m.robot);
  for (int k = 0; k <= kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    model::forwardKinematics(m.robot, d, q[i]);
    EXPECT_LT((d.contact_pos - kin.targets[i]).norm(), 1e-5) << "knot " << k;
    EXPECT_LT((model::toolRotation(d).col(2) + m.contact.n).norm(), 1e-5) << "tool normal";
    // The posture's component in the task's null space vanishes (min |q - z| on the pose set).
    ocp::Vec6 r;
    ocp::Mat6Q J;
    ASSERT_TRUE(ocp::poseResidual(m, d, 1.0, 1.0, q[i], kin.targets[i], r, J));
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
    const int rank = static_cast<int>((svd.singularValues().array() > 1e-8).count());
    ASSERT_EQ(rank, 5) << "3 position + 2 tool-axis directions";
    const Eigen::MatrixXd null = svd.matrixV().rightCols(model::kNq - rank);
    const Eigen::VectorXd offset = q[i] - z[i];
    EXPECT_LT((null.transpose() * offset).norm(), 1e-4 * offset.norm()) << "knot " << k;
  }
}

TEST_F(IkFixture, CouplingTradesThePoseAgainstThePosture) {
  // With a strong pull the solution moves towards z: the block minimises both terms.
  Knots z, q_weak, q_strong;
  for (int k = 0; k <= kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    kin.targets[i] = m.contact.p_s;
    z[i] = nominal;
    z[i][1] += 0.2;
    q_weak[i] = q_strong[i] = nominal;
  }
  solver::IkInfo weak, strong;
  ASSERT_EQ(ik->solve(kin, z, 1e-2, q_weak, weak), solver::IkStatus::kConverged);
  ASSERT_EQ(ik->solve(kin, z, 1e4, q_strong, strong), solver::IkStatus::kConverged);
  EXPECT_LT((q_strong[0] - z[0]).norm(), (q_weak[0] - z[0]).norm());
  EXPECT_GT(strong.max_task_error, weak.max_task_error);
}

TEST_F(IkFixture, UnreachableOrNonFiniteTargetsLeaveThePreviousSolution) {
  Knots z, q;
  for (int k = 0; k <= kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    kin.targets[i] = m.contact.p_s;
    z[i] = q[i] = nominal;
  }
  kin.targets[2] = model::Vec3(3.0, 0.0, 0.5);  // 3 m away: beyond the iiwa's 0.82 m reach
  const Knots before = q;
  solver::IkInfo info;
  EXPECT_EQ(ik->solve(kin, z, 1.0, q, info), solver::IkStatus::kUnreachable);
  for (std::size_t i = 0; i <= kN; ++i) EXPECT_EQ(q[i], before[i]);
  kin.targets[2] = model::Vec3(std::nan(""), 0.0, 0.5);
  EXPECT_EQ(ik->solve(kin, z, 1.0, q, info), solver::IkStatus::kNonFinite);
  for (std::size_t i = 0; i <= kN; ++i) EXPECT_EQ(q[i], before[i]);
  kin.targets[2] = m.contact.p_s;
  z[3][0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ik->solve(kin, z, 1.0, q, info), solver::IkStatus::kNonFinite);
  EXPECT_EQ(ik->solve(kin, before, -1.0, q, info), solver::IkStatus::kNonFinite) << "rho < 0";
}

TEST_F(IkFixture, SolveDoesNotAllocate) {
  Knots z, q;
  for (int k = 0; k <= kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    kin.targets[i] = m.contact.p_s + model::Vec3(0.01 * k, 0, 0);
    z[i] = q[i] = nominal;
  }
  solver::IkInfo info;
  solver::IkStatus s{};
  EXPECT_EQ(test_support::allocationsDuring([&] { s = ik->solve(kin, z, 1.0, q, info); }), 0u);
  EXPECT_EQ(s, solver::IkStatus::kConverged);
}

}  // namespace
