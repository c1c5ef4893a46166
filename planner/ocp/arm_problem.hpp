#pragma once
// The arm task as an iLQR problem: the coupled arm + contact step (planner/model) and the
// tracking cost (planner/ocp/cost.hpp) over a horizon of N knots. The caller fills the knot
// targets (from planner/reference) before each solve.

#include <array>

#include "planner/model/coupled_dynamics.hpp"
#include "planner/ocp/cost.hpp"
#include "planner/solver/ilqr.hpp"

namespace planner::ocp {

template <int N>
class ArmProblem {
 public:
  static constexpr int kNx = model::kNx, kNu = model::kNu, kN = N;
  using Derivs = solver::StageDerivatives<kNx, kNu>;

  ArmProblem(const model::CoupledModel& model, const CostWeights& weights)
      : model_(model), weights_(weights), data_(model) {}

  /// What knot k (0..N) tracks.
  std::array<KnotTarget, N + 1> targets{};

  bool step(int, const VecX& x, const VecU& u, VecX& x_next) noexcept {
    return model::step(model_, data_, x, u, x_next) == model::ModelStatus::kOk;
  }
  bool linearize(int, const VecX& x, const VecU& u, VecX& x_next, MatXX& A, MatXU& B) noexcept {
    return model::stepLinearization(model_, data_, x, u, x_next, A, B) == model::ModelStatus::kOk;
  }
  bool stageCost(int k, const VecX& x, const VecU& u, Derivs& d, bool) noexcept {
    if (ocp::stageCost(model_, data_, weights_, x, u, target(k), cost_) != CostStatus::kOk) {
      return false;
    }
    copy(d);
    return true;
  }
  bool terminalCost(const VecX& x, Derivs& d, bool) noexcept {
    if (ocp::terminalCost(model_, data_, weights_, x, target(N), cost_) != CostStatus::kOk) {
      return false;
    }
    copy(d);
    return true;
  }

 private:
  const KnotTarget& target(int k) const noexcept { return targets[static_cast<std::size_t>(k)]; }
  void copy(Derivs& d) const noexcept {
    d.value = cost_.value;
    d.lx = cost_.lx;
    d.lu = cost_.lu;
    d.lxx = cost_.lxx;
    d.lux = cost_.lxu.transpose();
    d.luu = cost_.luu;
  }

  const model::CoupledModel& model_;
  CostWeights weights_;
  model::CoupledData data_;
  CostDerivatives cost_;
};

}  // namespace planner::ocp
