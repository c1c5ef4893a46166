#pragma once
// The DDP block of the ADMM: a base problem (dynamics + its own cost) plus the augmented
// Lagrangian terms that pull the state and control towards their targets,
//   l_k(x, u) + 1/2 sum_i wx_i (x_i - tx_k,i)^2 + 1/2 sum_i wu_i (u_i - tu_k,i)^2,
// with diagonal weights (the ADMM penalties rho per block) and per-knot targets (projected
// copy minus scaled dual). Knot 0 has no state term: x_0 is fixed by the initial condition.
// Satisfies the Problem interface of ilqr.hpp.

#include <array>
#include <utility>

#include "planner/solver/ilqr.hpp"

namespace planner::solver {

template <class Base>
class AugmentedProblem {
 public:
  static constexpr int kNx = Base::kNx, kNu = Base::kNu, kN = Base::kN;
  using X = Eigen::Matrix<double, kNx, 1>;
  using U = Eigen::Matrix<double, kNu, 1>;
  using Derivs = StageDerivatives<kNx, kNu>;

  explicit AugmentedProblem(Base& base) noexcept : base_(&base) {}

  void setBase(Base& base) noexcept { base_ = &base; }
  Base& base() noexcept { return *base_; }

  X x_weight = X::Zero();  ///< diagonal state weights
  U u_weight = U::Zero();  ///< diagonal control weights
  std::array<X, kN + 1> x_target{};
  std::array<U, kN> u_target{};

  /// The augmented terms are squares with non-negative weights: bounded below if the base is.
  bool nonNegativeCost() const noexcept requires requires(const Base& b) { b.nonNegativeCost(); }
  {
    return base_->nonNegativeCost() && (x_weight.array() >= 0).all() &&
           (u_weight.array() >= 0).all();
  }

  template <class... A>
  bool step(A&&... a) noexcept {
    return base_->step(std::forward<A>(a)...);
  }
  template <class... A>
  bool linearize(A&&... a) noexcept {
    return base_->linearize(std::forward<A>(a)...);
  }
  bool stageCost(int k, const X& x, const U& u, Derivs& d, bool derivatives) noexcept {
    if (!base_->stageCost(k, x, u, d, derivatives)) return false;
    const auto i = static_cast<std::size_t>(k);
    if (k > 0) addState(x, x_target[i], d, derivatives);
    const U e = u - u_target[i];
    d.value += 0.5 * e.dot(u_weight.cwiseProduct(e));
    if (derivatives) {
      d.lu += u_weight.cwiseProduct(e);
      d.luu.diagonal() += u_weight;
    }
    return std::isfinite(d.value);
  }
  bool terminalCost(const X& x, Derivs& d, bool derivatives) noexcept {
    if (!base_->terminalCost(x, d, derivatives)) return false;
    addState(x, x_target[kN], d, derivatives);
    return std::isfinite(d.value);
  }

 private:
  void addState(const X& x, const X& target, Derivs& d, bool derivatives) const noexcept {
    const X e = x - target;
    d.value += 0.5 * e.dot(x_weight.cwiseProduct(e));
    if (!derivatives) return;  // the solver's scratch: only the value is asked for
    d.lx += x_weight.cwiseProduct(e);
    d.lxx.diagonal() += x_weight;
  }

  Base* base_;
};

}  // namespace planner::solver
