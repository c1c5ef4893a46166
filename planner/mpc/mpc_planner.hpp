#pragma once
// The asynchronous receding-horizon planner of the paper's Fig. 5 as a pure object (the
// firmware's planner thread only calls it): from a measured state at task time t and the plan
// being executed, it solves the next plan, which starts at t + delay (the expected solve time),
// so that when it reaches the control thread its first knot is about "now".
//
// - Prediction: the measured state is carried over the delay along the executing plan,
//   x(t + delay) ~ x_meas + x_plan(t + delay) - x_plan(t) (the paper starts from the measured
//   state; the delay is what makes the asynchronous plan line up).
// - Warm start: the ADMM state (every primal and dual variable) shifted by the knots elapsed
//   since the last plan's start (the paper's code restarted from zero every cycle).
// - Reference: the task's path and force profile sampled from t + delay on the knot grid, on the
//   surface as last measured: moved along n by the caller's surface offset (a pulsing or
//   misplaced pad; the force state already carries the indentation, the pose task must follow
//   the surface too or it holds the tip at the configured height against the force task).
// - Gains: the DDP block's feedback gains, exported with the plan's sign convention
//   du = K (x_plan - x) (iLQR's u = u_ff + K_ilqr (x - x_nom), so K = -K_ilqr).
//
// Task time: [ns] since the start of tracking; the caller maps it to its clock. Solves that
// fail, are stopped by the caller's budget or return non-finite values publish nothing; the ADMM
// keeps its committed state as the next warm start. No heap after construction.

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>

#include "planner/mpc/plan.hpp"
#include "planner/mpc/task_posture.hpp"
#include "planner/ocp/arm_admm.hpp"
#include "planner/reference/force_profile.hpp"
#include "planner/reference/horizon.hpp"
#include "planner/reference/path.hpp"

namespace planner::mpc {

/// What one replan did.
enum class MpcStatus : std::uint8_t {
  kPublished,    ///< a new plan was written
  kSolveFailed,  ///< the ADMM failed (see admm_status): nothing written
  kDeadline,     ///< the caller's stop (its time budget) ended the solve: nothing written
  kNonFinite,    ///< the measurement, the reference or the solution was not finite
  kNotStarted,   ///< replan() before a successful start()
};

[[nodiscard]] constexpr const char* toString(MpcStatus status) noexcept {
  switch (status) {
    case MpcStatus::kPublished:
      return "published";
    case MpcStatus::kSolveFailed:
      return "solve failed";
    case MpcStatus::kDeadline:
      return "deadline";
    case MpcStatus::kNonFinite:
      return "non-finite";
    case MpcStatus::kNotStarted:
      return "not started";
  }
  return "unknown";
}

struct MpcOutcome {
  MpcStatus status = MpcStatus::kNotStarted;
  solver::AdmmStatus admm_status = solver::AdmmStatus::kNotInitialized;
  solver::AdmmInfo info;
  int shifted_knots = 0;  ///< warm-start shift applied
};

[[nodiscard]] constexpr solver::AdmmVariant variantFromConfig() noexcept {
  switch (config::mpc::kVariant) {
    case config::mpc::AdmmVariant::k3BlockConsensus:
      return solver::AdmmVariant::k3Consensus;
    case config::mpc::AdmmVariant::k3BlockSequential:
      return solver::AdmmVariant::k3Sequential;
    case config::mpc::AdmmVariant::k2BlockSequential:
      return solver::AdmmVariant::k2Sequential;
  }
  return solver::AdmmVariant::k3Consensus;
}

/// The ADMM settings of one firmware MPC solve: AdmmSettings::mpc() with config::mpc's caps.
[[nodiscard]] inline solver::AdmmSettings firmwareMpcSettings() noexcept {
  solver::AdmmSettings s = solver::AdmmSettings::mpc();
  s.max_iterations = config::mpc::kAdmmIterations;
  s.ddp_iterations = config::mpc::kDdpIterations;
  return s;
}

template <int N>
class MpcPlanner {
 public:
  using Admm = ocp::ArmAdmm<N>;
  using PlanN = Plan<N>;

  /// Set-up (allocates the ADMM workspace once). `model` must outlive the planner.
  MpcPlanner(const model::CoupledModel& model, const reference::Path& path,
             const reference::ForceProfile& force,
             solver::AdmmVariant variant = variantFromConfig(),
             const ocp::CostWeights& weights = ocp::CostWeights::fromConfig())
      : model_(model),
        path_(path),
        force_(force),
        variant_(variant),
        admm_(std::make_unique<Admm>(model, weights)),
        dt_ns_(secondsToNs(model.dt)) {}

  /// The first plan, from task time 0: a cold solve with `cold`'s caps (the offline ones by
  /// default) from the pressed start `start` (its hold torques are the torque regulariser's
  /// nominal). Writes `out` and returns kPublished, or a failure status.
  MpcOutcome start(const PressedStart& pressed, PlanN& out,
                   const solver::AdmmSettings& cold = solver::AdmmSettings{}) {
    return start(pressed, out, cold, [] { return false; });
  }
  /// The same, stopped by the caller's budget `stop()` (kDeadline: nothing written).
  template <class Stop>
  MpcOutcome start(const PressedStart& start, PlanN& out, const solver::AdmmSettings& cold,
                   Stop&& stop) {
    MpcOutcome outcome;
    nominal_.fill(start.hold);
    // The guess lives with the planner (the whole task's trajectory is too large for a thread's
    // stack), so a start at run time allocates nothing.
    typename Admm::Traj& guess = *guess_;
    for (auto& x : guess.x) x.setZero();
    guess.x[0] = start.x;
    for (auto& u : guess.u) u = start.hold;
    if (!sample(0) || !admm_->initialize(guess)) {
      outcome.status = MpcStatus::kNonFinite;
      return outcome;
    }
    admm_->solver().settings() = cold;
    outcome.admm_status = admm_->solve(variant_, start.x, outcome.info, std::forward<Stop>(stop));
    admm_->solver().settings() = firmwareMpcSettings();
    last_start_ns_ = 0;
    outcome.status = finish(outcome.admm_status, 0, 0, out);
    started_ = outcome.status == MpcStatus::kPublished;
    return outcome;
  }

  /// One receding-horizon solve from x_meas measured at task time t_ns, with the executing plan
  /// `current` (for the prediction over the delay; id 0: none). `stop()` is the caller's budget.
  /// surface_offset [m]: the surface's displacement along n from the configured plane.
  template <class Stop>
  MpcOutcome replan(std::int64_t t_ns, const VecX& x_meas, std::int64_t delay_ns,
                    const PlanN& current, PlanN& out, Stop&& stop,
                    double surface_offset = 0.0) noexcept {
    MpcOutcome outcome;
    if (!started_) return outcome;
    if (!x_meas.allFinite() || !std::isfinite(surface_offset)) {
      outcome.status = MpcStatus::kNonFinite;
      return outcome;
    }
    const std::int64_t t_start = t_ns + delay_ns;
    const VecX x0 = predictAlongPlan(current, t_ns, t_start, x_meas);
    // The previous solution, moved onto the new grid (whole knots; the rest is the warm start's
    // approximation, corrected by the solve).
    const std::int64_t elapsed = t_start - last_start_ns_;
    const std::int64_t shift = elapsed > 0 ? (elapsed + dt_ns_ / 2) / dt_ns_ : 0;
    outcome.shifted_knots = static_cast<int>(shift < N ? shift : N);
    admm_->solver().shift(outcome.shifted_knots);
    if (!sample(t_start, surface_offset)) {
      outcome.status = MpcStatus::kNonFinite;
      return outcome;
    }
    outcome.admm_status = admm_->solve(variant_, x0, outcome.info, std::forward<Stop>(stop));
    // Whatever the solve committed is the next warm start, on the grid of t_start.
    if (outcome.admm_status != solver::AdmmStatus::kNonFinite) last_start_ns_ = t_start;
    outcome.status = finish(outcome.admm_status, t_start, t_ns, out);
    if (outcome.status == MpcStatus::kPublished) out.surface_offset = surface_offset;
    return outcome;
  }

  [[nodiscard]] bool started() const noexcept { return started_; }
  [[nodiscard]] std::uint64_t published() const noexcept { return next_id_ - 1; }
  [[nodiscard]] const reference::Path& path() const noexcept { return path_; }
  [[nodiscard]] const reference::ForceProfile& forceProfile() const noexcept { return force_; }
  [[nodiscard]] const model::CoupledModel& model() const noexcept { return model_; }
  Admm& admm() noexcept { return *admm_; }

 private:
  static bool usable(solver::AdmmStatus s) noexcept {
    return s == solver::AdmmStatus::kConverged || s == solver::AdmmStatus::kMaxIterations;
  }

  bool sample(std::int64_t t_start_ns, double surface_offset = 0.0) noexcept {
    const double t0 = config::time::nsToSeconds(t_start_ns);
    if (reference::sampleHorizon(path_, force_, t0, model_.dt, ref_) !=
        reference::ReferenceStatus::kOk) {
      return false;
    }
    for (auto& knot : ref_) knot.path.p += surface_offset * model_.contact.n;
    return admm_->setReference(ref_, nominal_) == reference::ReferenceStatus::kOk;
  }

  MpcStatus finish(solver::AdmmStatus s, std::int64_t t_start, std::int64_t t_measured,
                   PlanN& out) noexcept {
    if (s == solver::AdmmStatus::kStopped) return MpcStatus::kDeadline;
    if (s == solver::AdmmStatus::kNonFinite) return MpcStatus::kNonFinite;
    if (!usable(s)) return MpcStatus::kSolveFailed;
    const auto& traj = admm_->solver().state().traj;
    const auto& gains = admm_->solver().feedbackGains();
    for (std::size_t k = 0; k <= static_cast<std::size_t>(N); ++k) {
      if (!traj.x[k].allFinite()) return MpcStatus::kNonFinite;
    }
    for (std::size_t k = 0; k < static_cast<std::size_t>(N); ++k) {
      if (!traj.u[k].allFinite() || !gains[k].allFinite()) return MpcStatus::kNonFinite;
    }
    out.id = next_id_++;
    out.start_ns = t_start;
    out.dt_ns = dt_ns_;
    out.knots = N;
    out.source = s == solver::AdmmStatus::kConverged ? PlanSource::kMpcConverged
                                                     : PlanSource::kMpcIterations;
    out.has_gains = true;
    out.surface_offset = 0.0;
    out.state_seq = 0;
    out.measured_ns = t_measured;
    out.x = traj.x;
    out.u = traj.u;
    for (std::size_t k = 0; k < static_cast<std::size_t>(N); ++k) out.K[k] = -gains[k];
    return MpcStatus::kPublished;
  }

  const model::CoupledModel& model_;
  reference::Path path_;
  reference::ForceProfile force_;
  solver::AdmmVariant variant_;
  std::unique_ptr<Admm> admm_;
  std::unique_ptr<typename Admm::Traj> guess_ = std::make_unique<typename Admm::Traj>();
  std::int64_t dt_ns_;
  std::array<model::VecU, N + 1> nominal_{};
  reference::ReferenceHorizon<N> ref_{};
  std::int64_t last_start_ns_ = 0;
  std::uint64_t next_id_ = 1;
  bool started_ = false;
};

}  // namespace planner::mpc
