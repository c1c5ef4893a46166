// The moves outside tracking against the independent KDL chain: the contact point follows the
// line with the profile's timing, the tool stays normal, the speed stays bounded.

#include <gtest/gtest.h>

#include <kdl/chainfksolverpos_recursive.hpp>

#include "config/task.hpp"
#include "firmware/motion/linear_motion.hpp"
#include "planner/mpc/task_posture.hpp"
#include "tests/support/no_alloc.hpp"
#include "tools/reference/kdl_chain.hpp"

namespace {

using namespace firmware::motion;
namespace model = planner::model;

constexpr double kDt = 0.001;              // [s] the control period
constexpr std::int64_t kDtNs = 1'000'000;  // [ns]

struct KdlTip {
  Eigen::Vector3d contact;  // [m] tip centre - R n
  Eigen::Vector3d axis;     // tool z axis
};

KdlTip kdlTip(const VecQ& q, const Vec3& n) {
  static const KDL::Chain chain = reference::makeKdlChain();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::Frame f;
  EXPECT_GE(fk.JntToCart(reference::toJntArray(q), f), 0);
  const Eigen::Vector3d centre = reference::toEigen(f.p);
  return {centre - config::robot::kTool.tip_radius * n, reference::toEigen(f.M).col(2)};
}

class LinearMotionTest : public ::testing::Test {
 protected:
  model::RobotModel robot = model::RobotModel::fromConfig();
  Vec3 n = Vec3::UnitZ();
  Vec3 start_point{0.55, 0.0, 0.16};
  VecQ q0 = *planner::mpc::solvePosture(
      robot, start_point, n, Eigen::Map<const VecQ>(config::task::kNominalPosture.data()));
};

TEST_F(LinearMotionTest, MinJerkMoveFollowsTheLineAndArrivesOnTime) {
  LinearMotion motion(robot);
  const Vec3 to = start_point + Vec3(0.03, -0.02, -0.04);  // 5.4 cm
  constexpr double kSpeed = 0.02;
  ASSERT_EQ(motion.start(q0, to, n, kSpeed, Profile::kMinJerk, 0), MotionStatus::kMoving);
  const double duration = (to - start_point).norm() / kSpeed;
  VecQ q = q0, qd = VecQ::Zero();
  double worst_line = 0, worst_axis = 0, peak_speed = 0;
  Eigen::Vector3d previous = start_point;
  int k = 1;
  MotionStatus s = MotionStatus::kMoving;
  for (; k < static_cast<int>(2 * duration / kDt) && s != MotionStatus::kReached; ++k) {
    s = motion.update(k * kDtNs, kDt, q, qd);
    ASSERT_NE(s, MotionStatus::kNonFinite);
    const KdlTip tip = kdlTip(q, n);
    // The min-jerk point of the line at this time, computed here from its definition.
    const double tau = std::min(k * kDt / duration, 1.0);
    const double sj = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
    const Eigen::Vector3d expected = start_point + sj * (to - start_point);
    worst_line = std::max(worst_line, (tip.contact - expected).norm());
    worst_axis = std::max(worst_axis, (tip.axis + n).norm());
    peak_speed = std::max(peak_speed, (tip.contact - previous).norm() / kDt);
    previous = tip.contact;
  }
  EXPECT_EQ(s, MotionStatus::kReached);
  EXPECT_NEAR(k * kDt, duration, 0.01);
  EXPECT_LT(worst_line, 1e-4);  // one IK step per millisecond keeps up with the line
  EXPECT_LT(worst_axis, 1e-5);
  EXPECT_LT(peak_speed, 1.875 * kSpeed * 1.05);  // min-jerk peaks at 15/8 of the mean
  EXPECT_LT((kdlTip(q, n).contact - to).norm(), config::motion::kReachTolerance);
}

TEST_F(LinearMotionTest, ConstantSpeedMoveTravelsAtItsSpeed) {
  LinearMotion motion(robot);
  const Vec3 to = start_point - 0.05 * n;
  constexpr double kSpeed = 0.01;
  ASSERT_EQ(motion.start(q0, to, n, kSpeed, Profile::kConstantSpeed, 0), MotionStatus::kMoving);
  VecQ q = q0, qd = VecQ::Zero();
  for (int k = 1; k <= 1000; ++k)
    ASSERT_EQ(motion.update(k * kDtNs, kDt, q, qd), MotionStatus::kMoving);
  EXPECT_NEAR(motion.travelled(), kSpeed * 1.0, 1e-12);
  EXPECT_NEAR((kdlTip(q, n).contact - start_point).norm(), kSpeed * 1.0, 1e-4);
}

TEST_F(LinearMotionTest, RejectsNonFiniteInputsWithoutTouchingTheReference) {
  LinearMotion motion(robot);
  EXPECT_EQ(motion.start(q0, Vec3(std::nan(""), 0, 0), n, 0.01, Profile::kMinJerk, 0),
            MotionStatus::kNonFinite);
  EXPECT_EQ(motion.start(q0, start_point, n, 0.0, Profile::kMinJerk, 0), MotionStatus::kNonFinite);
  ASSERT_EQ(motion.start(q0, start_point - 0.01 * n, n, 0.01, Profile::kMinJerk, 0),
            MotionStatus::kMoving);
  VecQ q = q0, qd = VecQ::Zero();
  q(2) = std::nan("");
  EXPECT_EQ(motion.update(kDtNs, kDt, q, qd), MotionStatus::kNonFinite);
}

// A move that starts with the tool tilted (as the tracking may leave it) sets it upright at
// the joint rate limit, never in one step, and still ends on the line's end point with the
// tool normal (checked on the KDL chain).
TEST_F(LinearMotionTest, ATiltedToolIsSetUprightAtTheJointRateLimit) {
  LinearMotion motion(robot);
  VecQ q = q0;
  q(5) += 0.3;  // the wrist bent: the tool tilted by ~0.3 rad
  const Vec3 from = kdlTip(q, n).contact;
  const Vec3 to = from + config::motion::kRetractDistance * n;
  ASSERT_EQ(motion.start(q, to, n, config::motion::kRetractSpeed, Profile::kMinJerk, 0),
            MotionStatus::kMoving);
  VecQ qd = VecQ::Zero();
  double fastest = 0;
  MotionStatus s = MotionStatus::kMoving;
  int k = 1;
  for (; k < 20'000 && s != MotionStatus::kReached; ++k) {
    const VecQ before = q;
    s = motion.update(k * kDtNs, kDt, q, qd);
    ASSERT_NE(s, MotionStatus::kNonFinite);
    fastest = std::max(fastest, (q - before).cwiseAbs().maxCoeff() / kDt);
  }
  EXPECT_LE(fastest, config::motion::kMaxJointRate * (1 + 1e-9));
  EXPECT_GT(motion.rateLimitedSteps(), 100U) << "the tilt was corrected at the limit";
  EXPECT_EQ(s, MotionStatus::kReached);
  const KdlTip tip = kdlTip(q, n);
  EXPECT_LT((tip.contact - to).norm(), config::motion::kReachTolerance);
  EXPECT_LT((tip.axis + n).norm(), 1e-3);
}

TEST_F(LinearMotionTest, UpdateDoesNotAllocate) {
  LinearMotion motion(robot);
  ASSERT_EQ(motion.start(q0, start_point - 0.01 * n, n, 0.01, Profile::kMinJerk, 0),
            MotionStatus::kMoving);
  VecQ q = q0, qd = VecQ::Zero();
  const auto allocations = test_support::allocationsDuring([&] {
    for (int k = 1; k <= 100; ++k) (void)motion.update(k * kDtNs, kDt, q, qd);
  });
  EXPECT_EQ(allocations, 0U);
}

}  // namespace
