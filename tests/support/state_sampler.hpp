#pragma once
// Joint states drawn uniformly inside the configured limits (config::robot, not the model's
// copy of them), for the tests that compare the model with KDL.

#include <random>

#include "config/robot.hpp"
#include "planner/model/types.hpp"

namespace test_support {

using planner::model::kNq;
using planner::model::Vec3;
using planner::model::VecQ;

/// Joint states drawn uniformly inside the configured limits (not the model's copy of them).
class StateSampler {
 public:
  explicit StateSampler(unsigned seed) : rng_(seed) {}

  VecQ position() {
    VecQ q;
    for (int i = 0; i < kNq; ++i) {
      const config::LinkSpec& l = config::robot::kLinks[static_cast<std::size_t>(i)];
      q[i] = uniform(l.q_min, l.q_max);
    }
    return q;
  }

  VecQ velocity() {
    VecQ qd;
    for (int i = 0; i < kNq; ++i) {
      const double v = config::robot::kLinks[static_cast<std::size_t>(i)].qd_max;
      qd[i] = uniform(-v, v);
    }
    return qd;
  }

  VecQ acceleration() {
    VecQ qdd;
    for (int i = 0; i < kNq; ++i) qdd[i] = uniform(-5.0, 5.0);
    return qdd;
  }

  Vec3 force() { return {uniform(-20, 20), uniform(-20, 20), uniform(0, 40)}; }

 private:
  double uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(rng_); }
  std::mt19937_64 rng_;
};

}  // namespace test_support
