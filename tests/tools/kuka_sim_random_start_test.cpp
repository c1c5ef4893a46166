// kuka_sim's seeded random start (issue 16: closed-loop tests from 20 start poses) against an
// independent kinematics: the planner's model of the arm (built from config/, not from the
// MJCF the simulator's IK ran on) puts the tip where the draw asked, the tool along -n, every
// joint inside its limits by the margin; the same seed gives the same start, twenty seeds
// spread the shoulder, elbow and wrist turns; the simulator starts there.

#include "tools/kuka_sim/random_start.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "config/contact.hpp"
#include "config/robot.hpp"
#include "config/tools/sim.hpp"
#include "planner/model/kinematics.hpp"
#include "planner/model/robot_model.hpp"
#include "tools/kuka_sim/options.hpp"
#include "tools/kuka_sim/simulator.hpp"

namespace {

using namespace kuka_sim;
namespace cs = config::sim;

constexpr int kSeeds = 20;
constexpr double kTipTolerance = 1e-4;  // [m] the simulator's IK and the planner's model agree
constexpr double kMinSpread = 0.25;     // [rad] over the seeds, each turned joint

Vec3 configNormal() {
  return {config::contact::kNormal.x, config::contact::kNormal.y, config::contact::kNormal.z};
}

TEST(RandomStart, TwentySeedsPutTheToolAboveThePadInsideTheLimits) {
  const Plant plant(SOFTMPC_KUKA_SIM_MODEL);
  const planner::model::RobotModel robot = planner::model::RobotModel::fromConfig();
  planner::model::RobotData data(robot);
  const Vec3 n = configNormal();
  const planner::model::Vec3 n_e(n[0], n[1], n[2]);
  const planner::model::Vec3 p0 = planner::model::toEigen(config::contact::kPoint);
  std::array<double, kNq> lo{}, hi{};
  lo.fill(1e9);
  hi.fill(-1e9);
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const RandomStart s = randomStart(plant, n, static_cast<std::uint64_t>(seed));
    planner::model::VecQ q;
    for (std::size_t i = 0; i < kNq; ++i) {
      const config::LinkSpec& l = config::robot::kLinks[i];
      EXPECT_GE(s.q[i], l.q_min + cs::kRandomStartJointMargin) << seed << " joint " << i;
      EXPECT_LE(s.q[i], l.q_max - cs::kRandomStartJointMargin) << seed << " joint " << i;
      q[static_cast<Eigen::Index>(i)] = s.q[i];
      lo[i] = std::min(lo[i], s.q[i]);
      hi[i] = std::max(hi[i], s.q[i]);
    }
    planner::model::forwardKinematics(robot, data, q);
    const planner::model::Vec3 tip = data.tip_pos;
    EXPECT_LT((tip - planner::model::Vec3(s.tip[0], s.tip[1], s.tip[2])).norm(), kTipTolerance)
        << seed;
    const double height = (tip - p0).dot(n_e) - config::robot::kTool.tip_radius;
    EXPECT_NEAR(height, s.clearance, kTipTolerance) << seed;
    EXPECT_GE(s.clearance, cs::kRandomStartMinClearance);
    EXPECT_LE(s.clearance, cs::kRandomStartMaxClearance);
    const planner::model::Vec3 in_plane = (tip - p0) - (tip - p0).dot(n_e) * n_e;
    EXPECT_LE(in_plane.norm(), std::sqrt(2.0) * cs::kRandomStartPlaneOffset + kTipTolerance);
    EXPECT_GT(planner::model::toolRotation(data).col(2).dot(-n_e), std::cos(1e-3)) << seed;
  }
  // The shoulder, elbow and wrist turns are spread over a few tenths of a radian (the issue's
  // "elbow and wrist turned by a few tenths"), not the nominal posture's null space; the IK
  // takes some of each turn back to hold the tool along -n.
  for (const std::size_t j : {0U, 2U, 4U, 6U}) {
    EXPECT_GT(hi[j] - lo[j], kMinSpread) << "joint " << j;
  }
}

TEST(RandomStart, TheSameSeedGivesTheSameStart) {
  const Plant plant(SOFTMPC_KUKA_SIM_MODEL);
  const RandomStart a = randomStart(plant, configNormal(), 42);
  const RandomStart b = randomStart(plant, configNormal(), 42);
  const RandomStart c = randomStart(plant, configNormal(), 43);
  EXPECT_EQ(a.q, b.q);
  EXPECT_NE(a.q, c.q);
}

TEST(RandomStart, TheSimulatorStartsThereAndTheOptionSetsIt) {
  CommandLine c;
  const std::vector<std::string_view> tokens{"--start-seed", "7"};
  ASSERT_EQ(parseCommandLine(tokens, c), "");
  ASSERT_TRUE(c.simulator.start_seed.has_value());
  EXPECT_EQ(*c.simulator.start_seed, 7U);
  for (const std::string_view bad : {"-1", "x", "1.5"}) {
    CommandLine d;
    const std::vector<std::string_view> t{"--start-seed", bad};
    EXPECT_NE(parseCommandLine(t, d), "") << bad;
  }
  SimulatorOptions o = c.simulator;
  o.model_path = SOFTMPC_KUKA_SIM_MODEL;
  const Simulator sim(o);
  const Plant plant(SOFTMPC_KUKA_SIM_MODEL);
  EXPECT_EQ(sim.startPosture(), randomStart(plant, configNormal(), 7).q);
  EXPECT_EQ(sim.summary().start_q, sim.startPosture());
}

}  // namespace
