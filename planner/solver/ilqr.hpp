#pragma once
// Fixed-size iLQR (DDP with Gauss-Newton second-order terms), templated on the dimensions and
// the horizon, every matrix fixed size and the workspace built once.
//   backward pass: Levenberg-Marquardt regularisation mu I on Q_uu, raised and retried when its
//                  Cholesky fails (a status, never an exception);
//   forward pass:  backtracking line search on the actual / predicted cost reduction;
//   stopping:      relative cost change, feed-forward norm, iteration cap, or an external stop
//                  request (the planner owns no clock: the caller's `stop()` decides budgets);
//   exports:       the feed-forward and feedback gains of the last backward pass.
//
// A Problem provides, for k = 0..N-1 (stage) and the terminal knot:
//   static constexpr int kNx, kNu, kN;
//   bool step(int k, const X& x, const U& u, X& x_next);
//   bool linearize(int k, const X& x, const U& u, X& x_next, MatXX& A, MatXU& B);
//   bool stageCost(int k, const X& x, const U& u, StageDerivatives& d, bool derivatives);
//   bool terminalCost(const X& x, StageDerivatives& d, bool derivatives);
// each returning false on a non-finite or failed evaluation.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>

#include "config/config.hpp"

namespace planner::solver {

enum class SolverStatus : std::uint8_t {
  kConverged,      ///< cost change or feed-forward below tolerance
  kMaxIterations,  ///< iteration cap reached; the best trajectory so far is returned
  kStopped,        ///< the caller's stop request (deadline); best trajectory so far
  kNonFinite,      ///< a model or cost evaluation failed on the initial guess
  kNoDescent       ///< regularisation or line search exhausted; best trajectory so far
};

struct IlqrSettings {
  int max_iterations = config::ilqr::kMaxIterations;
  double cost_tolerance = config::ilqr::kCostTolerance;
  double gradient_tolerance = config::ilqr::kGradientTolerance;
  double reg_init = config::ilqr::kRegularizationInit;
  double reg_min = config::ilqr::kRegularizationMin;
  double reg_max = config::ilqr::kRegularizationMax;
  double reg_factor = config::ilqr::kRegularizationFactor;
  int line_search_steps = config::ilqr::kLineSearchSteps;
  double armijo = config::ilqr::kLineSearchArmijo;
};

template <int Nx, int Nu>
struct StageDerivatives {
  double value = 0;
  Eigen::Matrix<double, Nx, 1> lx = Eigen::Matrix<double, Nx, 1>::Zero();
  Eigen::Matrix<double, Nu, 1> lu = Eigen::Matrix<double, Nu, 1>::Zero();
  Eigen::Matrix<double, Nx, Nx> lxx = Eigen::Matrix<double, Nx, Nx>::Zero();
  Eigen::Matrix<double, Nu, Nx> lux = Eigen::Matrix<double, Nu, Nx>::Zero();
  Eigen::Matrix<double, Nu, Nu> luu = Eigen::Matrix<double, Nu, Nu>::Zero();
};

template <int Nx, int Nu, int N>
struct Trajectory {
  std::array<Eigen::Matrix<double, Nx, 1>, N + 1> x;
  std::array<Eigen::Matrix<double, Nu, 1>, N> u;
};

struct SolveInfo {
  int iterations = 0;
  double cost = 0;
  double regularization = 0;
  SolverStatus status = SolverStatus::kMaxIterations;
};

template <int Nx, int Nu, int N>
class Ilqr {
 public:
  using X = Eigen::Matrix<double, Nx, 1>;
  using U = Eigen::Matrix<double, Nu, 1>;
  using MatXX = Eigen::Matrix<double, Nx, Nx>;
  using MatXU = Eigen::Matrix<double, Nx, Nu>;
  using MatUX = Eigen::Matrix<double, Nu, Nx>;
  using MatUU = Eigen::Matrix<double, Nu, Nu>;
  using Traj = Trajectory<Nx, Nu, N>;
  using Derivs = StageDerivatives<Nx, Nu>;

  explicit Ilqr(const IlqrSettings& settings = {}) : settings_(settings) {}

  /// Optimises traj in place: traj.x[0] is the initial state, traj.u the initial guess (warm
  /// start), traj.x is re-rolled from them. `stop()` is asked once per iteration.
  template <class Problem, class Stop>
  SolverStatus solve(Problem& problem, Traj& traj, SolveInfo& info, Stop&& stop) noexcept {
    static_assert(Problem::kNx == Nx && Problem::kNu == Nu && Problem::kN == N);
    info = SolveInfo{};
    double cost = 0;
    if (!rollout(problem, traj.x[0], traj.u, nullptr, 0.0, traj, cost)) {
      info.status = SolverStatus::kNonFinite;
      return info.status;
    }
    double mu = settings_.reg_init;
    info.cost = cost;
    for (info.iterations = 0; info.iterations < settings_.max_iterations; ++info.iterations) {
      if (stop()) return finish(info, SolverStatus::kStopped, mu);
      if (!linearizeAll(problem, traj)) return finish(info, SolverStatus::kNoDescent, mu);
      double dV1 = 0, dV2 = 0;
      while (!backward(mu, dV1, dV2)) {
        mu *= settings_.reg_factor;
        if (mu > settings_.reg_max) return finish(info, SolverStatus::kNoDescent, mu);
      }
      if (k_norm_ <= settings_.gradient_tolerance) {
        return finish(info, SolverStatus::kConverged, mu);
      }
      // Line search on alpha: predicted reduction -(alpha dV1 + alpha^2 / 2 dV2).
      double alpha = 1.0;
      bool accepted = false;
      double new_cost = cost;
      for (int ls = 0; ls < settings_.line_search_steps; ++ls, alpha *= 0.5) {
        const double predicted = -(alpha * dV1 + 0.5 * alpha * alpha * dV2);
        if (rollout(problem, traj.x[0], traj.u, &traj, alpha, candidate_, new_cost) &&
            cost - new_cost >= settings_.armijo * predicted && new_cost <= cost) {
          accepted = true;
          break;
        }
      }
      if (!accepted) {
        mu *= settings_.reg_factor;
        if (mu > settings_.reg_max) return finish(info, SolverStatus::kNoDescent, mu);
        continue;
      }
      traj = candidate_;
      const double change = cost - new_cost;
      cost = new_cost;
      info.cost = cost;
      mu = std::max(settings_.reg_min, mu / settings_.reg_factor);
      if (change <= settings_.cost_tolerance * std::max(1.0, std::abs(cost))) {
        ++info.iterations;
        return finish(info, SolverStatus::kConverged, mu);
      }
    }
    return finish(info, SolverStatus::kMaxIterations, mu);
  }

  /// Feedback gains u = u_ff + K (x - x_nominal) of the last backward pass, and feed-forward
  /// steps k (the controller uses K with the solution trajectory).
  const std::array<MatUX, N>& feedbackGains() const noexcept { return K_; }
  const std::array<U, N>& feedforwardSteps() const noexcept { return k_; }

  /// Caps and tolerances, adjustable between solves (the ADMM sets its per-block caps).
  IlqrSettings& settings() noexcept { return settings_; }

 private:
  SolverStatus finish(SolveInfo& info, SolverStatus s, double mu) const noexcept {
    info.status = s;
    info.regularization = mu;
    return s;
  }

  /// Rolls the dynamics from x0. With `nominal`, u_k = nominal.u_k + alpha k_k + K_k (x_k -
  /// nominal.x_k) (a forward pass); without, u_k = u[k] as given. Writes out and its cost.
  template <class Problem>
  bool rollout(Problem& problem, const X& x0, const std::array<U, N>& u, const Traj* nominal,
               double alpha, Traj& out, double& cost) noexcept {
    out.x[0] = x0;
    cost = 0;
    for (int k = 0; k < N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      out.u[i] = u[i];
      if (nominal != nullptr) {
        out.u[i] += alpha * k_[i] + K_[i] * (out.x[i] - nominal->x[i]);
      }
      if (!problem.stageCost(k, out.x[i], out.u[i], scratch_, false)) return false;
      cost += scratch_.value;
      if (!problem.step(k, out.x[i], out.u[i], out.x[i + 1])) return false;
    }
    if (!problem.terminalCost(out.x[N], scratch_, false)) return false;
    cost += scratch_.value;
    return std::isfinite(cost);
  }

  template <class Problem>
  bool linearizeAll(Problem& problem, const Traj& traj) noexcept {
    X x_next;
    for (int k = 0; k < N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (!problem.linearize(k, traj.x[i], traj.u[i], x_next, A_[i], B_[i])) return false;
      if (!problem.stageCost(k, traj.x[i], traj.u[i], l_[i], true)) return false;
    }
    return problem.terminalCost(traj.x[N], l_[N], true);
  }

  /// Riccati recursion with mu I on Q_uu; false if a Cholesky fails.
  bool backward(double mu, double& dV1, double& dV2) noexcept {
    X Vx = l_[N].lx;
    MatXX Vxx = l_[N].lxx;
    dV1 = dV2 = 0;
    k_norm_ = 0;
    for (int k = N - 1; k >= 0; --k) {
      const auto i = static_cast<std::size_t>(k);
      const Derivs& l = l_[i];
      const MatXX& A = A_[i];
      const MatXU& B = B_[i];
      VxxB_.noalias() = Vxx * B;
      const X Qx = l.lx + A.transpose() * Vx;
      const U Qu = l.lu + B.transpose() * Vx;
      MatXX Qxx = l.lxx;
      Qxx.noalias() += A.transpose() * Vxx * A;
      MatUU Quu = l.luu;
      Quu.noalias() += B.transpose() * VxxB_;
      MatUX Qux = l.lux;
      Qux.noalias() += VxxB_.transpose() * A;
      MatUU Quu_reg = Quu;
      Quu_reg.diagonal().array() += mu;
      llt_.compute(Quu_reg);
      if (llt_.info() != Eigen::Success) return false;
      k_[i] = -llt_.solve(Qu);
      K_[i] = -llt_.solve(Qux);
      k_norm_ = std::max(k_norm_, k_[i].template lpNorm<Eigen::Infinity>());
      dV1 += k_[i].dot(Qu);
      dV2 += k_[i].dot(Quu * k_[i]);
      Vx =
          Qx + K_[i].transpose() * (Quu * k_[i]) + K_[i].transpose() * Qu + Qux.transpose() * k_[i];
      Vxx =
          Qxx + K_[i].transpose() * Quu * K_[i] + K_[i].transpose() * Qux + Qux.transpose() * K_[i];
      Vxx = 0.5 * (Vxx + Vxx.transpose()).eval();
    }
    return true;
  }

  IlqrSettings settings_;
  std::array<MatXX, N> A_;
  std::array<MatXU, N> B_;
  std::array<Derivs, N + 1> l_;
  std::array<MatUX, N> K_{};
  std::array<U, N> k_{};
  MatXU VxxB_;
  Eigen::LLT<MatUU> llt_;
  Derivs scratch_;
  Traj candidate_;
  double k_norm_ = 0;
};

}  // namespace planner::solver
