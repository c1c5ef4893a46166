#pragma once
// The receding-horizon planner at the control rate: one real-time iteration of the penalised
// iLQR (planner/solver/ilqr.hpp prepare + feedback) per measured state, a pure object like
// MpcPlanner (same plans, same prediction over the delay, same reference on the measured
// surface), so that a plan can follow every control cycle.
//
// - Warm start: the last published plan sampled on the new grid (x and u interpolated between
//   its knots, its gains held), so plans 1 ms apart on a 20 ms grid move by a fraction of a
//   knot, not by a rounded whole one. prepare() rolls its controls out open loop from the new
//   initial state: with its gains as well, a 12 mm push off the path diverged within 24 plans
//   (the stuck contact's gains over-correct large errors, mpc_planner_test), open loop it came
//   back to 1.4 um in 1 s (rti_planner_test).
// - Trust region: no torque of the warm start moves by more than config::rti::kMaxControlStep
//   per iteration, so a measured state the model does not explain (a stiffer pad) is followed
//   over several plans, not at once.
// - Constraints: the penalty formulation of ocp/penalty_problem.hpp (the boxes, the force band
//   and the contact cone as quadratic penalties, exact gradients).
// - Start: a cold iLQR solve to convergence (config::rti's caps) from the pressed start.
// - Gains: those of the iteration's backward pass, exported as du = K (x_plan - x).
//
// Solves that fail or return non-finite values publish nothing; the warm start stays the last
// published plan. No heap after construction.

#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>

#include "config/planner.hpp"
#include "planner/mpc/mpc_planner.hpp"
#include "planner/ocp/penalty_problem.hpp"

namespace planner::mpc {

/// What one real-time replan did.
struct RtiOutcome {
  MpcStatus status = MpcStatus::kNotStarted;
  solver::SolverStatus solver_status = solver::SolverStatus::kNonFinite;
  solver::SolveInfo info;
  double shifted_knots = 0.0;  ///< warm-start shift applied (fractional)
  /// [ns] the two parts of the iteration by the caller's clock (0 without one): prepare (the
  /// rollout with every knot's linearisation, the backward pass) and feedback (the forward pass).
  std::int64_t prepare_ns = 0;
  std::int64_t feedback_ns = 0;
};

/// The default clock of replan(): none (the planner owns no clock).
struct NoClock {
  constexpr std::int64_t operator()() const noexcept { return 0; }
};

/// The settings of the cold first solve: the iLQR to convergence within config::rti's cap.
[[nodiscard]] inline solver::IlqrSettings rtiStartSettings() noexcept {
  solver::IlqrSettings s;
  s.max_iterations = config::rti::kStartIterations;
  return s;
}

template <int N>
class RtiPlanner {
 public:
  using PlanN = Plan<N>;
  using Problem = ocp::ArmProblem<N>;
  using Penalised = ocp::PenaltyProblem<N>;
  using Solver = solver::Ilqr<model::kNx, model::kNu, N>;
  using Traj = typename Solver::Traj;
  using Gains = std::array<Eigen::Matrix<double, model::kNu, model::kNx>, N>;

  /// Set-up (allocates the workspace once). `model` must outlive the planner.
  RtiPlanner(const model::CoupledModel& model, const reference::Path& path,
             const reference::ForceProfile& force,
             const ocp::CostWeights& weights = ocp::CostWeights::fromConfig(),
             const ocp::PenaltyWeights& penalties = {})
      : model_(model),
        path_(path),
        force_(force),
        problem_(std::make_unique<Problem>(model, weights)),
        penalised_(std::make_unique<Penalised>(*problem_, model,
                                               ocp::Bounds::fromRobot(model.robot), penalties)),
        solver_(std::make_unique<Solver>()),
        dt_ns_(secondsToNs(model.dt)) {
    solver_->settings().rti_max_step = config::rti::kMaxControlStep;
  }

  /// The first plan, from task time 0: the iLQR to convergence (`cold`'s caps) from the pressed
  /// start, its hold torques the guess and the torque regulariser's nominal.
  RtiOutcome start(const PressedStart& pressed, PlanN& out,
                   const solver::IlqrSettings& cold = rtiStartSettings()) noexcept {
    return start(pressed, out, cold, [] { return false; });
  }
  /// The same, stopped by the caller's budget `stop()` (kDeadline: nothing written).
  template <class Stop>
  RtiOutcome start(const PressedStart& pressed, PlanN& out, const solver::IlqrSettings& cold,
                   Stop&& stop) noexcept {
    RtiOutcome outcome;
    hold_ = pressed.hold;
    Traj& guess = *work_;
    guess.x[0] = pressed.x;
    for (auto& u : guess.u) u = pressed.hold;
    if (!pressed.x.allFinite() || !setReference(0, 0.0)) {
      outcome.status = MpcStatus::kNonFinite;
      return outcome;
    }
    const solver::IlqrSettings rti = solver_->settings();
    solver_->settings() = cold;
    outcome.solver_status =
        solver_->solve(*penalised_, guess, outcome.info, std::forward<Stop>(stop));
    solver_->settings() = rti;
    outcome.status =
        publish(outcome.solver_status, guess, solver_->feedbackGains(), 0, 0, 0.0, out);
    started_ = outcome.status == MpcStatus::kPublished;
    return outcome;
  }

  /// One real-time iteration from x_meas measured at task time t_ns: the plan starts at
  /// t_ns + delay_ns from the state predicted over the delay along `current` (id 0: none).
  /// surface_offset [m]: the surface's displacement along n from the configured plane. `clock()`
  /// [ns], if given, times the iteration's two parts.
  template <class Clock = NoClock>
  RtiOutcome replan(std::int64_t t_ns, const VecX& x_meas, std::int64_t delay_ns,
                    const PlanN& current, PlanN& out, double surface_offset = 0.0,
                    Clock&& clock = {}) noexcept {
    RtiOutcome outcome;
    if (!started_) return outcome;
    if (!x_meas.allFinite() || !std::isfinite(surface_offset)) {
      outcome.status = MpcStatus::kNonFinite;
      return outcome;
    }
    const std::int64_t t_start = t_ns + delay_ns;
    const VecX x0 = predictAlongPlan(current, t_ns, t_start, x_meas);
    outcome.shifted_knots =
        static_cast<double>(t_start - last_->start_ns) / static_cast<double>(dt_ns_);
    warmStartAt(t_start);
    const std::int64_t t0 = clock();
    if (!setReference(t_start, surface_offset) || !solver_->prepare(*penalised_, x0, *work_)) {
      outcome.status = MpcStatus::kNonFinite;
      return outcome;
    }
    const std::int64_t t1 = clock();
    outcome.solver_status = solver_->feedback(*penalised_, x0, *work_, outcome.info);
    outcome.prepare_ns = t1 - t0;
    outcome.feedback_ns = clock() - t1;
    outcome.status = publish(outcome.solver_status, *work_, solver_->feedbackGains(), t_start, t_ns,
                             surface_offset, out);
    return outcome;
  }

  [[nodiscard]] bool started() const noexcept { return started_; }
  [[nodiscard]] std::uint64_t published() const noexcept { return last_->id; }
  [[nodiscard]] const model::CoupledModel& model() const noexcept { return model_; }
  Solver& solver() noexcept { return *solver_; }
  Problem& problem() noexcept { return *problem_; }
  Penalised& penalised() noexcept { return *penalised_; }

 private:
  /// The reference from task time t [ns] on the knot grid, moved along n by the offset; the
  /// contact constraint's path normal and curvature with it.
  bool setReference(std::int64_t t_ns, double surface_offset) noexcept {
    if (reference::sampleHorizon(path_, force_, config::time::nsToSeconds(t_ns), model_.dt, ref_) !=
        reference::ReferenceStatus::kOk) {
      return false;
    }
    for (std::size_t k = 0; k <= static_cast<std::size_t>(N); ++k) {
      ref_[k].path.p += surface_offset * model_.contact.n;
      problem_->targets[k] = ocp::pressedTarget(model_, ref_[k], hold_);
      penalised_->path_normal[k] = ref_[k].path.normal;
      penalised_->kappa[k] = ref_[k].path.kappa;
    }
    return true;
  }

  /// work_ <- the last published plan sampled at t_start + k dt.
  void warmStartAt(std::int64_t t_start) noexcept {
    PlanSample s;
    Traj& w = *work_;
    for (int k = 0; k <= N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      // Past the plan's end the sample holds its last knot (kExpired): a usable warm start.
      (void)samplePlan(*last_, t_start + static_cast<std::int64_t>(k) * dt_ns_, s);
      w.x[i] = s.x;
      if (k < N) w.u[i] = s.u;
    }
  }

  MpcStatus publish(solver::SolverStatus s, const Traj& traj, const Gains& gains,
                    std::int64_t t_start, std::int64_t t_measured, double surface_offset,
                    PlanN& out) noexcept {
    if (s == solver::SolverStatus::kStopped) return MpcStatus::kDeadline;
    if (s == solver::SolverStatus::kNonFinite) return MpcStatus::kNonFinite;
    if (s == solver::SolverStatus::kNoDescent && !started_) return MpcStatus::kSolveFailed;
    for (const auto& x : traj.x) {
      if (!x.allFinite()) return MpcStatus::kNonFinite;
    }
    for (std::size_t k = 0; k < static_cast<std::size_t>(N); ++k) {
      if (!traj.u[k].allFinite() || !gains[k].allFinite()) return MpcStatus::kNonFinite;
    }
    last_->id += 1;
    last_->start_ns = t_start;
    last_->dt_ns = dt_ns_;
    last_->knots = N;
    last_->source = s == solver::SolverStatus::kConverged ? PlanSource::kMpcConverged
                                                          : PlanSource::kMpcIterations;
    last_->has_gains = true;
    last_->surface_offset = surface_offset;
    last_->state_seq = 0;
    last_->measured_ns = t_measured;
    last_->x = traj.x;
    last_->u = traj.u;
    for (std::size_t k = 0; k < static_cast<std::size_t>(N); ++k) last_->K[k] = -gains[k];
    out = *last_;
    return MpcStatus::kPublished;
  }

  const model::CoupledModel& model_;
  reference::Path path_;
  reference::ForceProfile force_;
  std::unique_ptr<Problem> problem_;
  std::unique_ptr<Penalised> penalised_;
  std::unique_ptr<Solver> solver_;
  std::unique_ptr<Traj> work_ = std::make_unique<Traj>();
  std::unique_ptr<PlanN> last_ = std::make_unique<PlanN>();  ///< the last published plan
  std::int64_t dt_ns_;
  model::VecU hold_ = model::VecU::Zero();
  reference::ReferenceHorizon<N> ref_{};
  bool started_ = false;
};

}  // namespace planner::mpc
