#pragma once
// The ADMM of the paper (Formulation 2, Algorithm 1, Appendix B) in scaled form, over three
// blocks: the whole-body dynamics (DDP on the dynamics' own cost plus the augmented terms),
// the kinematics (differential IK on the pose task plus its coupling term) and the projection
// onto the constraint sets. The state is x = [q (Nq); lambda (Nl)], lambda = (qd, F) for the
// arm. Consistency holds at knots 1..N (x_0 is the fixed initial state) and stages 0..N-1.
//
// Variants (z = projected copies q_bar, u_bar, lambda_bar; v = scaled duals):
//   k3Consensus  (Algorithm 1): DDP towards (q_bar - v_j, u_bar - v_u, lambda_bar - v_f) and IK
//                towards q_bar - v_ik, both from iterate k (independent: `parallel` may run
//                them concurrently); q_bar = P_J(1/2 (q_hat + v_ik + q + v_j)).
//   k3Sequential (Appendix B): DDP towards both q_hat - v_ik and q_bar - v_j; then IK towards
//                q + v_ik; q_bar = P_J(q + v_j).
//   k2Sequential (no IK block): the pose task is in the DDP cost; q_bar = P_J(q + v_j).
// Residuals as in Boyd et al. 2011 sec. 3.3 (primal r = A x + B z, dual s = rho A^T B dz), as
// root-mean-square values so that the threshold (paper 1e-2) does not scale with the horizon.
//
// The solver works on a copy of its state and commits it only when the solve ends without a
// failure status: a bad reference, an unreachable pose or an infeasible initial state leave the
// previous solution intact.
//
// The caller provides
//   Dynamics: the Problem of ilqr.hpp (its cost without the pose task for the 3-block
//             variants, with it for k2Sequential),
//   Kinematics: as in differential_ik.hpp,
//   Projector: Status project(int k, VecQ& q, VecL& lambda),
//              Status projectControl(int k, VecU& u),   (Status: an enum with kOk,
//              kNonFinite, kNotConverged)
//              bool initialStateFeasible(const VecQ& q, const VecL& lambda)  (the boxes of
//              q and qd only: x_0's force and cone are what was measured).

#include <array>
#include <cmath>
#include <cstdint>

#include "config/solver.hpp"
#include "planner/solver/augmented_problem.hpp"
#include "planner/solver/differential_ik.hpp"
#include "planner/solver/ilqr.hpp"

namespace planner::solver {

enum class AdmmVariant : std::uint8_t { k3Consensus, k3Sequential, k2Sequential };

enum class AdmmStatus : std::uint8_t {
  kConverged,               ///< primal and dual residuals below tolerance
  kMaxIterations,           ///< ADMM cap reached; the last iterate is committed
  kStopped,                 ///< the caller's stop request; the last iterate is committed
  kNonFinite,               ///< a non-finite initial state, reference or penalty; nothing committed
  kInfeasibleInitialState,  ///< x_0 outside the joint position or velocity box; nothing committed
  kUnreachable,             ///< the IK block found a pose out of reach; nothing committed
  kDynamicsFailed,          ///< the DDP block failed (non-finite rollout); nothing committed
  kNotInitialized           ///< solve before a successful initialize()
};

struct AdmmSettings {
  double rho_joint = config::admm::kRhoJoint;
  double rho_torque = config::admm::kRhoTorque;
  double rho_lambda = config::admm::kRhoLambda;
  double primal_tolerance = config::admm::kPrimalTolerance;
  double dual_tolerance = config::admm::kDualTolerance;
  double relative_tolerance = config::admm::kRelativeTolerance;
  int max_iterations = config::admm::kMaxIterations;
  int ddp_iterations = config::admm::kDdpIterations;  ///< per ADMM iteration
  double relaxation = config::admm::kRelaxation;      ///< alpha in (0, 2); 1: none
  bool residual_balancing = config::admm::kResidualBalancing;
  double balance_ratio = config::admm::kBalanceRatio;
  double balance_factor = config::admm::kBalanceFactor;

  /// The caps of one warm-started MPC solve.
  static AdmmSettings mpc() noexcept {
    AdmmSettings s;
    s.max_iterations = config::admm::kMpcIterations;
    s.ddp_iterations = config::admm::kMpcDdpIterations;
    return s;
  }
};

struct AdmmInfo {
  int iterations = 0;      ///< ADMM iterations
  int ddp_iterations = 0;  ///< DDP iterations over all ADMM iterations (the paper's x-axis)
  double primal = 0;       ///< RMS primal residual of the last iteration
  double dual = 0;         ///< RMS dual residual of the last iteration
  double primal_max = 0;   ///< largest single consistency violation of the last iteration
  int projection_not_converged = 0;  ///< knot projections that hit their cap (counted, kept)
  SolverStatus ddp_status = SolverStatus::kConverged;  ///< of the last DDP call
  IkStatus ik_status = IkStatus::kConverged;           ///< of the last IK call
  double ik_task_error = 0;  ///< [m] largest task error of the last IK call
  AdmmStatus status = AdmmStatus::kMaxIterations;
};

/// Runs two independent callables; the default runs them one after the other (the planner owns
/// no thread; the firmware may pass one that runs them on two cores).
struct Sequential {
  template <class F, class G>
  void operator()(F&& f, G&& g) const {
    f();
    g();
  }
};

struct NoObserver {
  template <class A, class I>
  void operator()(const A&, const I&) const noexcept {}
};

template <int Nq, int Nl, int Nu, int Nr, int N>
class Admm {
 public:
  static constexpr int kNx = Nq + Nl;
  using X = Eigen::Matrix<double, kNx, 1>;
  using U = Eigen::Matrix<double, Nu, 1>;
  using VecQ = Eigen::Matrix<double, Nq, 1>;
  using VecL = Eigen::Matrix<double, Nl, 1>;
  using Ddp = Ilqr<kNx, Nu, N>;
  using Traj = typename Ddp::Traj;

  /// Every primal and (scaled) dual variable: what a warm start carries over.
  struct State {
    Traj traj;                        ///< DDP block: x 0..N, u 0..N-1
    std::array<VecQ, N + 1> q_hat{};  ///< IK block
    std::array<VecQ, N + 1> q_bar{};  ///< projection block
    std::array<VecL, N + 1> l_bar{};
    std::array<U, N> u_bar{};
    std::array<VecQ, N + 1> v_ik{}, v_j{};  ///< scaled duals
    std::array<VecL, N + 1> v_f{};
    std::array<U, N> v_u{};
    double rho_joint = 0, rho_torque = 0, rho_lambda = 0;  ///< current penalties
  };

  explicit Admm(const AdmmSettings& settings = {}) : settings_(settings) {}

  AdmmSettings& settings() noexcept { return settings_; }
  IkSettings& ikSettings() noexcept { return ik_.settings(); }
  const State& state() const noexcept { return state_; }
  /// The working iterate during a solve (for observers), equal to state() after a commit.
  const State& iterate() const noexcept { return work_; }
  /// Feedback gains of the last DDP backward pass of the committed solve.
  const std::array<Eigen::Matrix<double, Nu, kNx>, N>& feedbackGains() const noexcept {
    return gains_;
  }

  /// Cold start (paper: "the initial trajectory is generated by running forward dynamics with
  /// an initial guess of controls"): x rolled out from guess.x[0] with guess.u, the IK copy
  /// from its positions, the projected copies from the rollout, zero duals, the configured rho.
  /// False (nothing changed) if the rollout fails.
  template <class Dynamics, class Projector>
  [[nodiscard]] bool initialize(Dynamics& dynamics, const Traj& guess, Projector& proj) noexcept {
    work_.traj = guess;
    for (int k = 0; k < N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (!dynamics.step(k, work_.traj.x[i], work_.traj.u[i], work_.traj.x[i + 1])) return false;
    }
    State& s = state_;
    s.traj = work_.traj;
    for (int k = 0; k <= N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      s.q_hat[i] = q(s.traj.x[i]);
      s.q_bar[i] = q(s.traj.x[i]);
      s.l_bar[i] = lambda(s.traj.x[i]);
      (void)proj.project(k, s.q_bar[i], s.l_bar[i]);
      s.v_ik[i].setZero();
      s.v_j[i].setZero();
      s.v_f[i].setZero();
      if (k < N) {
        s.u_bar[i] = s.traj.u[i];
        (void)proj.projectControl(k, s.u_bar[i]);
        s.v_u[i].setZero();
      }
    }
    s.rho_joint = settings_.rho_joint;
    s.rho_torque = settings_.rho_torque;
    s.rho_lambda = settings_.rho_lambda;
    initialized_ = true;
    return true;
  }

  /// MPC warm start: every variable shifted `knots` earlier (the last ones repeated), so that
  /// knot 0 is where the previous plan was `knots` steps on.
  void shift(int knots) noexcept {
    if (knots <= 0) return;
    State& s = state_;
    shiftArray(s.traj.x, knots);
    shiftArray(s.traj.u, knots);
    shiftArray(s.q_hat, knots);
    shiftArray(s.q_bar, knots);
    shiftArray(s.l_bar, knots);
    shiftArray(s.u_bar, knots);
    shiftArray(s.v_ik, knots);
    shiftArray(s.v_j, knots);
    shiftArray(s.v_f, knots);
    shiftArray(s.v_u, knots);
  }

  /// Solves from x0 with the committed state as warm start. `stop()` is asked before every
  /// ADMM iteration; `observe(*this, info)` after every one.
  template <class Dynamics, class Kinematics, class Projector, class Stop,
            class Parallel = Sequential, class Observer = NoObserver>
  AdmmStatus solve(Dynamics& dynamics, Kinematics& kin, Projector& proj, AdmmVariant variant,
                   const X& x0, AdmmInfo& info, Stop&& stop, Parallel&& parallel = {},
                   Observer&& observe = {}) noexcept {
    info = AdmmInfo{};
    if (!initialized_) return fail(info, AdmmStatus::kNotInitialized);
    if (!x0.allFinite() ||
        !(settings_.rho_joint > 0 && settings_.rho_torque > 0 && settings_.rho_lambda > 0 &&
          settings_.relaxation > 0 && settings_.relaxation < 2)) {
      return fail(info, AdmmStatus::kNonFinite);
    }
    if (!proj.initialStateFeasible(q(x0), lambda(x0))) {
      return fail(info, AdmmStatus::kInfeasibleInitialState);
    }
    work_ = state_;
    State& w = work_;
    w.traj.x[0] = x0;
    AugmentedProblem<Dynamics> augmented(dynamics);
    ddp_.settings().max_iterations = settings_.ddp_iterations;
    const bool has_ik = variant != AdmmVariant::k2Sequential;
    AdmmStatus status = AdmmStatus::kMaxIterations;
    for (info.iterations = 0; info.iterations < settings_.max_iterations; ++info.iterations) {
      if (stop()) {
        status = AdmmStatus::kStopped;
        break;
      }
      setDdpTargets(variant, augmented);
      q_hat_prev_ = w.q_hat;
      IkStatus ik_status = IkStatus::kConverged;
      SolverStatus ddp_status = SolverStatus::kConverged;
      SolveInfo ddp_info;
      IkInfo ik_info;
      auto run_ddp = [&] { ddp_status = ddp_.solve(augmented, w.traj, ddp_info, stop); };
      if (variant == AdmmVariant::k3Consensus) {
        setIkTargets(variant);
        parallel(run_ddp,
                 [&] { ik_status = ik_.solve(kin, ik_target_, w.rho_joint, w.q_hat, ik_info); });
      } else {
        run_ddp();
        if (has_ik) {
          setIkTargets(variant);
          ik_status = ik_.solve(kin, ik_target_, w.rho_joint, w.q_hat, ik_info);
        }
      }
      info.ddp_iterations += ddp_info.iterations;
      info.ddp_status = ddp_status;
      info.ik_status = ik_status;
      info.ik_task_error = ik_info.max_task_error;
      if (ddp_status == SolverStatus::kNonFinite) return fail(info, AdmmStatus::kDynamicsFailed);
      if (ik_status == IkStatus::kNonFinite) return fail(info, AdmmStatus::kNonFinite);
      if (ik_status == IkStatus::kUnreachable) return fail(info, AdmmStatus::kUnreachable);
      if (!projectAndUpdate(proj, variant, info)) return fail(info, AdmmStatus::kNonFinite);
      observe(*this, info);
      if (info.primal <= primal_threshold_ && info.dual <= dual_threshold_) {
        ++info.iterations;
        status = AdmmStatus::kConverged;
        break;
      }
      if (settings_.residual_balancing) balance();
    }
    state_ = work_;
    gains_ = ddp_.feedbackGains();
    info.status = status;
    return status;
  }

 private:
  static VecQ q(const X& x) { return x.template head<Nq>(); }
  static VecL lambda(const X& x) { return x.template tail<Nl>(); }

  template <class A>
  static void shiftArray(A& a, int knots) noexcept {
    const int n = static_cast<int>(a.size());
    for (int i = 0; i < n; ++i) {
      a[static_cast<std::size_t>(i)] = a[static_cast<std::size_t>(std::min(i + knots, n - 1))];
    }
  }

  AdmmStatus fail(AdmmInfo& info, AdmmStatus s) noexcept {
    info.status = s;
    return s;
  }

  template <class Augmented>
  void setDdpTargets(AdmmVariant variant, Augmented& aug) const noexcept {
    const State& w = work_;
    const bool two_joint_terms = variant == AdmmVariant::k3Sequential;
    aug.x_weight.template head<Nq>().setConstant((two_joint_terms ? 2.0 : 1.0) * w.rho_joint);
    aug.x_weight.template tail<Nl>().setConstant(w.rho_lambda);
    aug.u_weight.setConstant(w.rho_torque);
    for (int k = 0; k <= N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      X& t = aug.x_target[i];
      if (two_joint_terms) {
        t.template head<Nq>() = 0.5 * ((w.q_hat[i] - w.v_ik[i]) + (w.q_bar[i] - w.v_j[i]));
      } else {
        t.template head<Nq>() = w.q_bar[i] - w.v_j[i];
      }
      t.template tail<Nl>() = w.l_bar[i] - w.v_f[i];
      if (k < N) aug.u_target[i] = w.u_bar[i] - w.v_u[i];
    }
  }

  void setIkTargets(AdmmVariant variant) noexcept {
    const State& w = work_;
    for (std::size_t i = 0; i <= static_cast<std::size_t>(N); ++i) {
      ik_target_[i] = variant == AdmmVariant::k3Consensus ? VecQ(w.q_bar[i] - w.v_ik[i])
                                                          : VecQ(q(w.traj.x[i]) + w.v_ik[i]);
    }
  }

  /// The projection block, the dual updates and the residuals. False on a non-finite value.
  template <class Projector>
  bool projectAndUpdate(Projector& proj, AdmmVariant variant, AdmmInfo& info) noexcept {
    State& w = work_;
    const bool consensus = variant == AdmmVariant::k3Consensus;
    const bool has_ik = variant != AdmmVariant::k2Sequential;
    const double a = settings_.relaxation;
    Residuals r{};
    for (int k = 0; k <= N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const VecQ qk = q(w.traj.x[i]);
      const VecL lk = lambda(w.traj.x[i]);
      if (k > 0) {
        const VecQ q_bar_old = w.q_bar[i];
        const VecQ q_hat_old = q_hat_prev_[i];
        const VecL l_bar_old = w.l_bar[i];
        // Over-relaxation (Boyd sec. 3.4.3): the blocks' outputs mixed with the old copies.
        const VecQ qk_r = a * qk + (1.0 - a) * q_bar_old;
        const VecQ qh_r = a * w.q_hat[i] + (1.0 - a) * q_bar_old;
        const VecL lk_r = a * lk + (1.0 - a) * l_bar_old;
        VecQ qb =
            consensus ? VecQ(0.5 * (qh_r + w.v_ik[i] + qk_r + w.v_j[i])) : VecQ(qk_r + w.v_j[i]);
        VecL lb = lk_r + w.v_f[i];
        const auto s = proj.project(k, qb, lb);
        using Status = decltype(s);
        if (s == Status::kNonFinite) return false;
        if (s == Status::kNotConverged) ++info.projection_not_converged;
        w.q_bar[i] = qb;
        w.l_bar[i] = lb;
        // Duals and primal residuals.
        const VecQ r_j = qk - qb;
        w.v_j[i] += qk_r - qb;
        r.add(r.kJoint, r_j);
        const VecL r_f = lk - lb;
        w.v_f[i] += lk_r - lb;
        r.add(r.kLambda, r_f);
        if (has_ik) {
          // Sequential: q_hat is the copy of q, so the relaxation does not apply to this pair.
          const VecQ r_ik = consensus ? VecQ(w.q_hat[i] - qb) : VecQ(qk - w.q_hat[i]);
          w.v_ik[i] += consensus ? VecQ(qh_r - qb) : r_ik;
          r.add(r.kJoint, r_ik);
        }
        // Dual residuals: rho A^T B (z+ - z).
        const VecQ dq_bar = qb - q_bar_old;
        if (consensus) {
          r.addDual(r.kJoint, w.rho_joint * dq_bar, 2);
        } else if (has_ik) {
          r.addDual(r.kJoint, w.rho_joint * (dq_bar + (w.q_hat[i] - q_hat_old)), 1);
        } else {
          r.addDual(r.kJoint, w.rho_joint * dq_bar, 1);
        }
        r.addDual(r.kLambda, w.rho_lambda * (lb - l_bar_old), 1);
        // |Ax|^2 and |Bz|^2 of the relative tolerance: the two sides of every constraint.
        r.ax += qk.squaredNorm() + lk.squaredNorm();
        r.bz += qb.squaredNorm() + lb.squaredNorm();
        if (consensus) {
          r.ax += w.q_hat[i].squaredNorm();
          r.bz += qb.squaredNorm();
        } else if (has_ik) {
          r.ax += qk.squaredNorm();
          r.bz += w.q_hat[i].squaredNorm();
        }
      }
      if (k < N) {
        const U uk = w.traj.u[i];
        const U u_bar_old = w.u_bar[i];
        const U uk_r = a * uk + (1.0 - a) * u_bar_old;
        U ub = uk_r + w.v_u[i];
        const auto s = proj.projectControl(k, ub);
        if (s == decltype(s)::kNonFinite) return false;
        w.u_bar[i] = ub;
        const U r_u = uk - ub;
        w.v_u[i] += uk_r - ub;
        r.add(r.kTorque, r_u);
        r.addDual(r.kTorque, w.rho_torque * (ub - u_bar_old), 1);
        r.ax += uk.squaredNorm();
        r.bz += ub.squaredNorm();
      }
    }
    info.primal = r.primalRms();
    info.dual = r.dualRms();
    info.primal_max = r.max;
    const double p = std::max(1.0, static_cast<double>(r.count));
    const double rel = settings_.relative_tolerance;
    primal_threshold_ = settings_.primal_tolerance + rel * std::sqrt(std::max(r.ax, r.bz) / p);
    dual_threshold_ = settings_.dual_tolerance;
    balance_ = r;
    return std::isfinite(info.primal) && std::isfinite(info.dual);
  }

  /// Per-block sums of squares of the primal and dual residuals.
  struct Residuals {
    enum Block { kJoint = 0, kTorque = 1, kLambda = 2 };
    std::array<double, 3> primal{}, dual{};
    std::array<int, 3> primal_count{}, dual_count{};
    int count = 0;
    double max = 0, ax = 0, bz = 0;

    template <class V>
    void add(Block b, const V& v) {
      primal[b] += v.squaredNorm();
      primal_count[b] += static_cast<int>(v.size());
      count += static_cast<int>(v.size());
      max = std::max(max, v.template lpNorm<Eigen::Infinity>());
    }
    template <class V>
    void addDual(Block b, const V& v, int copies) {
      dual[b] += copies * v.squaredNorm();
      dual_count[b] += copies * static_cast<int>(v.size());
    }
    double primalRms() const {
      return std::sqrt((primal[0] + primal[1] + primal[2]) / std::max(1, count));
    }
    double dualRms() const {
      const int n = dual_count[0] + dual_count[1] + dual_count[2];
      return std::sqrt((dual[0] + dual[1] + dual[2]) / std::max(1, n));
    }
    double primalRms(Block b) const { return std::sqrt(primal[b] / std::max(1, primal_count[b])); }
    double dualRms(Block b) const { return std::sqrt(dual[b] / std::max(1, dual_count[b])); }
  };

  /// Boyd sec. 3.4.1 per block; the scaled duals v = y / rho are rescaled with rho.
  void balance() noexcept {
    State& w = work_;
    auto adjust = [&](typename Residuals::Block b, double& rho, auto&&... duals) {
      const double rp = balance_.primalRms(b), rd = balance_.dualRms(b);
      double f = 1.0;
      if (rp > settings_.balance_ratio * rd) f = settings_.balance_factor;
      if (rd > settings_.balance_ratio * rp) f = 1.0 / settings_.balance_factor;
      if (f == 1.0) return;
      rho *= f;
      (scaleAll(duals, 1.0 / f), ...);
    };
    adjust(Residuals::kJoint, w.rho_joint, w.v_j, w.v_ik);
    adjust(Residuals::kTorque, w.rho_torque, w.v_u);
    adjust(Residuals::kLambda, w.rho_lambda, w.v_f);
  }
  template <class A>
  static void scaleAll(A& a, double f) noexcept {
    for (auto& v : a) v *= f;
  }

  AdmmSettings settings_;
  State state_{}, work_{};
  Ddp ddp_;
  DifferentialIk<Nq, Nr, N> ik_;
  std::array<VecQ, N + 1> q_hat_prev_{};  ///< the IK copy before this iteration's IK block
  std::array<VecQ, N + 1> ik_target_{};
  std::array<Eigen::Matrix<double, Nu, kNx>, N> gains_{};
  Residuals balance_{};
  double primal_threshold_ = 0, dual_threshold_ = 0;
  bool initialized_ = false;
};

}  // namespace planner::solver
