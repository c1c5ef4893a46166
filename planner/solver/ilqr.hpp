#pragma once
// Fixed-size iLQR (DDP with Gauss-Newton second-order terms), templated on the dimensions and
// the horizon, every matrix fixed size and the workspace built once.
//   backward pass: Levenberg-Marquardt regularisation mu I on Q_uu, raised and retried when its
//                  Cholesky fails (a status, never an exception);
//   forward pass:  backtracking line search on the actual / predicted cost reduction;
//   stopping:      relative cost change, feed-forward norm, iteration cap, or an external stop
//                  request (the planner owns no clock: the caller's `stop()` decides budgets);
//   exports:       the feed-forward and feedback gains of the last backward pass.
// Or one iteration per measured state (Diehl's real-time iteration on iLQR), in two parts:
//   prepare():     the warm start's controls (the last plan on the new grid) rolled out from
//                  the predicted initial state, linearising each knot on the way (one pass),
//                  then the backward pass;
//   feedback():    the forward pass from the measured initial state with the prepared step and
//                  gains at full step (the iteration's Newton step), halved only while the
//                  rollout fails or its cost grows past `rti_cost_growth` x the nominal's;
//                  no control moved by more than `rti_max_step` from the nominal's.
// prepare() can run before the measurement arrives; feedback() is then the only latency.
//
// A Problem provides, for k = 0..N-1 (stage) and the terminal knot:
//   static constexpr int kNx, kNu, kN;
//   bool step(int k, const X& x, const U& u, X& x_next);
//   bool linearize(int k, const X& x, const U& u, X& x_next, MatXX& A, MatXU& B);
//   bool stageCost(int k, const X& x, const U& u, StageDerivatives& d, bool derivatives);
//   bool terminalCost(const X& x, StageDerivatives& d, bool derivatives);
// each returning false on a non-finite or failed evaluation; with derivatives false only
// d.value is read. A knot's cost is evaluated right after its step or linearisation. Optional:
//   bool nonNegativeCost() const;
// true promises that every stage and terminal cost is >= 0: a line-search trial then stops as
// soon as its partial cost exceeds the current cost (it would be rejected anyway), before
// rolling into the states where a diverging trial makes the dynamics expensive or fail.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "config/solver.hpp"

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
  double rti_cost_growth = config::ilqr::kRtiCostGrowth;
  /// The real-time iteration's trust region [the controls' units]: feedback() changes no
  /// control of the prepared nominal by more than this (each element of alpha k + K dx is
  /// clamped to it). Unbounded by default; the RTI planner sets config::rti's.
  double rti_max_step = std::numeric_limits<double>::infinity();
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
    constexpr double kNoBound = std::numeric_limits<double>::infinity();
    if (!rollout(problem, traj.x[0], traj.u, nullptr, 0.0, kNoBound, traj, cost)) {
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
        if (rollout(problem, traj.x[0], traj.u, &traj, alpha, cost, candidate_, new_cost) &&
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

  /// Real-time iteration, part 1: rolls warm.u out from x0, linearising and costing every knot
  /// on the way, then the backward pass (mu raised on a failed factorisation). The rollout is
  /// the nominal of feedback(); false (nothing prepared) on a non-finite evaluation or no
  /// positive Q_uu.
  template <class Problem>
  bool prepare(Problem& problem, const X& x0, const Traj& warm) noexcept {
    static_assert(Problem::kNx == Nx && Problem::kNu == Nu && Problem::kN == N);
    prepared_ = false;
    Traj& nom = nominal_;
    nom.x[0] = x0;
    double cost = 0;
    for (int k = 0; k < N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      nom.u[i] = warm.u[i];
      if (!problem.linearize(k, nom.x[i], nom.u[i], nom.x[i + 1], A_[i], B_[i])) return false;
      if (!problem.stageCost(k, nom.x[i], nom.u[i], l_[i], true)) return false;
      cost += l_[i].value;
    }
    if (!problem.terminalCost(nom.x[N], l_[N], true)) return false;
    cost += l_[N].value;
    if (!std::isfinite(cost)) return false;
    double mu = settings_.reg_init, dV1 = 0, dV2 = 0;
    while (!backward(mu, dV1, dV2)) {
      mu *= settings_.reg_factor;
      if (mu > settings_.reg_max) return false;
    }
    nominal_cost_ = cost;
    prepared_mu_ = mu;
    prepared_ = true;
    return true;
  }

  /// Real-time iteration, part 2: the forward pass from x0 with the prepared k and K into out
  /// (u = nominal u + alpha k + K (x - nominal x), alpha = 1 unless the rollout fails or its
  /// cost exceeds rti_cost_growth x the nominal's: then halved, at most line_search_steps times,
  /// the last try alpha = 0, the prepared gains alone). info: 1 iteration, the cost, the mu of
  /// the backward pass. kNonFinite without a successful prepare() or when no try rolls out;
  /// kConverged when the step was below the gradient tolerance, else kMaxIterations.
  template <class Problem>
  SolverStatus feedback(Problem& problem, const X& x0, Traj& out, SolveInfo& info) noexcept {
    info = SolveInfo{};
    if (!prepared_) {
      info.status = SolverStatus::kNonFinite;
      return info.status;
    }
    const double bound = settings_.rti_cost_growth * std::max(nominal_cost_, 0.0);
    double alpha = 1.0;
    for (int ls = 0; ls <= settings_.line_search_steps; ++ls, alpha *= 0.5) {
      if (ls == settings_.line_search_steps) alpha = 0.0;
      double cost = 0;
      constexpr double kNoBound = std::numeric_limits<double>::infinity();
      if (rollout(problem, x0, nominal_.u, &nominal_, alpha, kNoBound, out, cost,
                  settings_.rti_max_step) &&
          (cost <= bound || alpha == 0.0)) {
        info.iterations = 1;
        info.cost = cost;
        const SolverStatus s = k_norm_ <= settings_.gradient_tolerance
                                   ? SolverStatus::kConverged
                                   : SolverStatus::kMaxIterations;
        return finish(info, s, prepared_mu_);
      }
    }
    return finish(info, SolverStatus::kNonFinite, prepared_mu_);
  }

  /// The nominal of the last prepare() (its rollout) and its cost.
  const Traj& preparedNominal() const noexcept { return nominal_; }
  [[nodiscard]] double preparedCost() const noexcept { return nominal_cost_; }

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
  /// nominal.x_k) (a forward pass; the change clamped to +-max_change); without, u_k = u[k] as
  /// given. Writes out and its cost; for a non-negative cost, gives up (false) once the partial
  /// cost exceeds `bound`.
  template <class Problem>
  bool rollout(Problem& problem, const X& x0, const std::array<U, N>& u, const Traj* nominal,
               double alpha, double bound, Traj& out, double& cost,
               double max_change = std::numeric_limits<double>::infinity()) noexcept {
    bool bounded = false;
    if constexpr (requires { problem.nonNegativeCost(); }) bounded = problem.nonNegativeCost();
    out.x[0] = x0;
    cost = 0;
    for (int k = 0; k < N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      out.u[i] = u[i];
      if (nominal != nullptr) {
        const U du = alpha * k_[i] + K_[i] * (out.x[i] - nominal->x[i]);
        out.u[i] += du.cwiseMax(-max_change).cwiseMin(max_change);
      }
      if (!problem.step(k, out.x[i], out.u[i], out.x[i + 1])) return false;
      if (!problem.stageCost(k, out.x[i], out.u[i], scratch_, false)) return false;
      cost += scratch_.value;
      if (bounded && !(cost <= bound)) return false;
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

  /// In-place Cholesky L L^T of the lower triangle of L_ (Eigen's LLT criterion: fails on a
  /// pivot <= 0). Fixed-size loops: Eigen's LLT goes through runtime-sized blocks.
  bool factorize() noexcept {
    MatUU& L = L_;
    for (int j = 0; j < Nu; ++j) {
      double d = L(j, j);
      for (int p = 0; p < j; ++p) d -= L(j, p) * L(j, p);
      if (d <= 0) return false;
      L(j, j) = std::sqrt(d);
      const double inv = 1.0 / L(j, j);
      for (int i = j + 1; i < Nu; ++i) {
        double v = L(i, j);
        for (int p = 0; p < j; ++p) v -= L(i, p) * L(j, p);
        L(i, j) = v * inv;
      }
    }
    return true;
  }

  /// rhs_ <- (L L^T)^-1 rhs_ by substitution on whole rows (the Nx + 1 right-hand sides).
  void solveInPlace() noexcept {
    const MatUU& L = L_;
    for (int i = 0; i < Nu; ++i) {
      for (int p = 0; p < i; ++p) rhs_.row(i) -= L(i, p) * rhs_.row(p);
      rhs_.row(i) /= L(i, i);
    }
    for (int i = Nu - 1; i >= 0; --i) {
      for (int p = i + 1; p < Nu; ++p) rhs_.row(i) -= L(p, i) * rhs_.row(p);
      rhs_.row(i) /= L(i, i);
    }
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
      // [A B]^T Vxx [A B] holds Q_xx, Q_ux and Q_uu in two products (each product of these
      // small sizes costs mostly its fixed overhead).
      AB_.template leftCols<Nx>() = A_[i];
      AB_.template rightCols<Nu>() = B_[i];
      VxxAB_.noalias() = Vxx * AB_;
      H_.noalias() = AB_.transpose() * VxxAB_;
      Eigen::Matrix<double, Nx + Nu, 1> g;
      g.noalias() = AB_.transpose() * Vx;
      const X Qx = l.lx + g.template head<Nx>();
      const U Qu = l.lu + g.template tail<Nu>();
      MatUU Quu = l.luu + H_.template bottomRightCorner<Nu, Nu>();
      const MatUX Qux = l.lux + H_.template bottomLeftCorner<Nu, Nx>();
      L_ = Quu;
      L_.diagonal().array() += mu;
      if (!factorize()) return false;
      // One solve for k and K: the columns [Qu, Qux].
      rhs_.col(0) = Qu;
      rhs_.template rightCols<Nx>() = Qux;
      solveInPlace();
      k_[i] = -rhs_.col(0);
      K_[i] = -rhs_.template rightCols<Nx>();
      const MatUX& K = K_[i];
      const U& kf = k_[i];
      k_norm_ = std::max(k_norm_, kf.template lpNorm<Eigen::Infinity>());
      const U Quu_k = Quu * kf;
      dV1 += kf.dot(Qu);
      dV2 += kf.dot(Quu_k);
      // Vx = Qx + K^T (Quu k + Qu) + Qux^T k; Vxx = Qxx + K^T Quu K + K^T Qux + Qux^T K, the
      // symmetric part of Qxx + 2 W with W = K^T (Quu K / 2 + Qux).
      Vx = Qx;
      Vx.noalias() += K.transpose() * (Quu_k + Qu);
      Vx.noalias() += Qux.transpose() * kf;
      MatUX half = Qux;
      half.noalias() += 0.5 * Quu * K;
      W_ = l.lxx + H_.template topLeftCorner<Nx, Nx>();
      W_.noalias() += 2.0 * K.transpose() * half;
      Vxx = 0.5 * (W_ + W_.transpose());
    }
    return true;
  }

  IlqrSettings settings_;
  std::array<MatXX, N> A_;
  std::array<MatXU, N> B_;
  std::array<Derivs, N + 1> l_;
  std::array<MatUX, N> K_{};
  std::array<U, N> k_{};
  // Backward-pass workspace.
  Eigen::Matrix<double, Nx, Nx + Nu> AB_, VxxAB_;           // [A B], Vxx [A B]
  Eigen::Matrix<double, Nx + Nu, Nx + Nu> H_;               // [A B]^T Vxx [A B]
  MatXX W_;                                                 // Qxx + 2 K^T (Quu K / 2 + Qux)
  MatUU L_;                                                 // Quu + mu I, then its Cholesky L
  Eigen::Matrix<double, Nu, Nx + 1, Eigen::RowMajor> rhs_;  // [Qu, Qux], then -[k, K]
  Derivs scratch_;
  Traj candidate_;
  double k_norm_ = 0;
  // Real-time iteration.
  Traj nominal_;
  double nominal_cost_ = 0;
  double prepared_mu_ = 0;
  bool prepared_ = false;
};

}  // namespace planner::solver
