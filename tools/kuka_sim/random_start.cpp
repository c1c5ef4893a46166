#include "tools/kuka_sim/random_start.hpp"

#include <cmath>
#include <random>

#include "config/config.hpp"
#include "config/tools/sim.hpp"
#include "firmware/setup/setup_error.hpp"

namespace kuka_sim {

namespace {

namespace cs = config::sim;
using firmware::setup::SetupError;
using firmware::setup::SetupFault;

Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec3 unit(const Vec3& a) {
  const double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  return {a[0] / l, a[1] / l, a[2] / l};
}

bool insideLimits(const JointVector& q) {
  for (std::size_t i = 0; i < q.size(); ++i) {
    const config::LinkSpec& l = config::robot::kLinks[i];
    if (!(q[i] >= l.q_min + cs::kRandomStartJointMargin &&
          q[i] <= l.q_max - cs::kRandomStartJointMargin)) {
      return false;
    }
  }
  return true;
}

}  // namespace

RandomStart randomStart(const Plant& plant, const Vec3& normal, std::uint64_t seed) {
  const Vec3 n = unit(normal);
  // Two directions in the pad's plane.
  const Vec3 t1 = unit(cross(n, std::abs(n[0]) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0}));
  const Vec3 t2 = cross(n, t1);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> clearance(cs::kRandomStartMinClearance,
                                                   cs::kRandomStartMaxClearance);
  std::uniform_real_distribution<double> offset(-cs::kRandomStartPlaneOffset,
                                                cs::kRandomStartPlaneOffset);
  std::uniform_real_distribution<double> turn(-cs::kRandomStartSpread, cs::kRandomStartSpread);
  const auto& p = config::contact::kPoint;
  const double radius = config::robot::kTool.tip_radius;
  for (int attempt = 1; attempt <= cs::kRandomStartAttempts; ++attempt) {
    RandomStart s;
    s.attempts = attempt;
    s.clearance = clearance(rng);
    const double a = offset(rng), b = offset(rng);
    const double lift = radius + s.clearance;
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<std::size_t>(k);
      s.tip[i] = (k == 0 ? p.x : k == 1 ? p.y : p.z) + lift * n[i] + a * t1[i] + b * t2[i];
    }
    JointVector seed_q = config::task::kNominalPosture;
    for (const std::size_t j : {0U, 2U, 4U, 6U}) seed_q[j] += turn(rng);
    try {
      s.q = plant.postureForTip(s.tip, seed_q);
    } catch (const SetupError&) {
      continue;  // out of reach from this seed: draw again
    }
    if (insideLimits(s.q)) return s;
  }
  throw SetupError(SetupFault::kConfiguration, "kuka_sim random start",
                   "no draw inside the joint limits", std::to_string(seed));
}

}  // namespace kuka_sim
