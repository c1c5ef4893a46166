#pragma once
// Random robot states inside the configured limits, for tests (fixed seeds, reproducible).

#include <random>

#include "planner/model/robot_model.hpp"

namespace test_support {

class RandomStates {
 public:
  explicit RandomStates(const planner::model::RobotModel& model, unsigned seed = 7)
      : model_(model), gen_(seed) {}

  planner::model::VecQ q() {
    planner::model::VecQ x;
    for (int i = 0; i < planner::model::kNq; ++i) x[i] = uniform(model_.q_min[i], model_.q_max[i]);
    return x;
  }
  planner::model::VecQ qd() {
    planner::model::VecQ x;
    for (int i = 0; i < planner::model::kNq; ++i) x[i] = uniform(-1, 1) * model_.qd_max[i];
    return x;
  }
  planner::model::VecQ uniformVec(double lo, double hi) {
    planner::model::VecQ x;
    for (int i = 0; i < planner::model::kNq; ++i) x[i] = uniform(lo, hi);
    return x;
  }
  planner::model::Vec3 vec3(double lo, double hi) {
    return {uniform(lo, hi), uniform(lo, hi), uniform(lo, hi)};
  }
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(gen_);
  }

 private:
  const planner::model::RobotModel& model_;
  std::mt19937_64 gen_;
};

/// ||a - b|| / max(||b||, floor): the relative error used throughout the tests.
template <class A, class B>
double relativeError(const A& a, const B& b, double floor = 1e-9) {
  const double nb = b.norm();
  return (a - b).norm() / (nb > floor ? nb : floor);
}

}  // namespace test_support
