#pragma once
// The arm task as an iLQR problem: the coupled arm + contact step (planner/model) and the
// tracking cost (planner/ocp/cost.hpp) over a horizon of N knots. The caller fills the knot
// targets (from planner/reference) before each solve.

#include <array>
#include <limits>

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

  /// Every term is a square with a non-negative weight (lets the line search stop early).
  bool nonNegativeCost() const noexcept {
    const CostWeights& w = weights_;
    return w.force >= 0 && w.position >= 0 && w.orientation >= 0 && w.velocity >= 0 &&
           (w.torque.array() >= 0).all() && w.terminal_scale >= 0;
  }

  bool step(int, const VecX& x, const VecU& u, VecX& x_next) noexcept {
    return track(x, model::step(model_, data_, x, u, x_next) == model::ModelStatus::kOk);
  }
  bool linearize(int, const VecX& x, const VecU& u, VecX& x_next, MatXX& A, MatXU& B) noexcept {
    return track(
        x, model::stepLinearization(model_, data_, x, u, x_next, A, B) == model::ModelStatus::kOk);
  }
  bool stageCost(int k, const VecX& x, const VecU& u, Derivs& d, bool derivatives) noexcept {
    const CostStatus st =
        ocp::stageCost(model_, data_, weights_, x, u, target(k), cost_, options(x, derivatives));
    return finish(x, st, derivatives, d);
  }
  bool terminalCost(const VecX& x, Derivs& d, bool derivatives) noexcept {
    const CostStatus st =
        ocp::terminalCost(model_, data_, weights_, x, target(N), cost_, options(x, derivatives));
    return finish(x, st, derivatives, d);
  }

  /// The whole cost of a trajectory (stages 0..N-1 and the terminal knot); NaN if a term fails.
  template <class Traj>
  double trajectoryCost(const Traj& t) noexcept {
    Derivs d;
    double c = 0;
    for (int k = 0; k < N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (!stageCost(k, t.x[i], t.u[i], d, false)) return std::numeric_limits<double>::quiet_NaN();
      c += d.value;
    }
    if (!terminalCost(t.x[N], d, false)) return std::numeric_limits<double>::quiet_NaN();
    return c + d.value;
  }

 private:
  const KnotTarget& target(int k) const noexcept { return targets[static_cast<std::size_t>(k)]; }

  /// The solver evaluates a knot's cost right after its step or linearisation, which leave
  /// data_.robot with the forward kinematics of that state's q: the cost reuses them.
  bool track(const VecX& x, bool ok) noexcept {
    kinematics_valid_ = ok;
    kinematics_q_ = model::positions(x);
    return ok;
  }
  CostOptions options(const VecX& x, bool derivatives) const noexcept {
    return {derivatives, kinematics_valid_ && model::positions(x) == kinematics_q_};
  }
  bool finish(const VecX& x, CostStatus st, bool derivatives, Derivs& d) noexcept {
    if (!track(x, st == CostStatus::kOk)) return false;
    d.value = cost_.value;
    if (derivatives) {
      d.lx = cost_.lx;
      d.lu = cost_.lu;
      d.lxx = cost_.lxx;
      d.lux = cost_.lxu.transpose();
      d.luu = cost_.luu;
    }
    return true;
  }

  const model::CoupledModel& model_;
  CostWeights weights_;
  model::CoupledData data_;
  CostDerivatives cost_;
  bool kinematics_valid_ = false;  ///< data_.robot holds the kinematics of kinematics_q_
  VecQ kinematics_q_ = VecQ::Zero();
};

}  // namespace planner::ocp
