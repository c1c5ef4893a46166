#pragma once
// The plan that crosses from the planner thread to the control thread (a latest-value buffer):
// the optimiser's knots of state x = [q, qd, F] and torque u, the feedback gains, the time of
// knot 0 on the control thread's clock, and the solve that produced it. Fixed size, no heap,
// nothrow default-constructible (what rt::LatestValue needs; not trivially copyable: Eigen's
// matrices declare their copy constructors); Knots is the horizon (config::horizon::kKnots for
// MPC, the whole task offline).
//
// samplePlan() reads it at a time t: x and u linearly interpolated between the knots around t
// (u is piecewise constant in the optimiser's discretisation, but the control runs 20x faster
// than the knots and a ramp does not kick the joints), the gains of the knot at or before t.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "config/planner.hpp"
#include "config/time.hpp"
#include "planner/model/types.hpp"

namespace planner::mpc {

using model::kNq;
using model::kNu;
using model::kNx;
using model::VecQ;
using model::VecU;
using model::VecX;
/// Feedback gain of one knot: du = K (x_plan - x).
using FeedbackGain = Eigen::Matrix<double, kNu, kNx>;

inline constexpr int kMpcKnots = config::horizon::kKnots;
using config::time::kNsPerSecond;
using config::time::secondsToNs;  // [ns] of a time in seconds, rounded (config/time.hpp)

/// What produced a plan (the planner's solve status as the control thread needs it).
enum class PlanSource : std::uint8_t {
  kNone,           ///< no plan yet
  kMpcConverged,   ///< MPC solve, residuals below tolerance
  kMpcIterations,  ///< MPC solve stopped by its iteration cap or budget (usable)
  kOffline,        ///< the whole task optimised once before the run
};

template <int Knots>
struct Plan {
  static_assert(Knots >= 1, "a plan has at least one control knot");
  static constexpr int kKnots = Knots;

  std::uint64_t id = 0;       ///< 0: no plan; increases with every published plan
  std::int64_t start_ns = 0;  ///< [ns] time of knot 0 (control thread's clock)
  std::int64_t dt_ns = secondsToNs(config::horizon::kDt);  ///< [ns] knot spacing
  int knots = 0;  ///< control knots in use (<= Knots); states: knots + 1
  PlanSource source = PlanSource::kNone;
  bool has_gains = false;       ///< K valid (else the control law's joint PD is used)
  double surface_offset = 0.0;  ///< [m] the surface displacement along n it was planned on
  /// The measured state it was solved from (the firmware's StateSnapshot::seq; 0: none, e.g. a
  /// set-up or offline plan): the first plan of a task must start from the settled arm.
  std::uint64_t state_seq = 0;
  /// [ns] time of that measurement (control thread's clock): start_ns less the delay planned
  /// over; how old the plan's feedback is when it arrives.
  std::int64_t measured_ns = 0;
  std::array<VecX, Knots + 1> x{};      // (knots + 1) x Nx
  std::array<VecU, Knots> u{};          // knots x Nu
  std::array<FeedbackGain, Knots> K{};  // knots x (Nu x Nx)

  /// [ns] end of the last control knot: beyond it the plan has nothing to say.
  [[nodiscard]] std::int64_t endNs() const noexcept {
    return start_ns + static_cast<std::int64_t>(knots) * dt_ns;
  }
};

using MpcPlan = Plan<kMpcKnots>;
/// The whole task, optimised once (the paper's open-loop case).
inline constexpr int kOfflineKnots = config::offline::kKnots;
using OfflinePlan = Plan<kOfflineKnots>;

enum class PlanSampleStatus : std::uint8_t {
  kOk,
  kNoPlan,       ///< id 0 or no knots
  kBeforeStart,  ///< t before knot 0: knot 0 returned
  kExpired,      ///< t past the last knot: the last state and control returned
  kNonFinite,    ///< the knots around t hold NaN or Inf: do not use
};

[[nodiscard]] constexpr const char* toString(PlanSampleStatus status) noexcept {
  switch (status) {
    case PlanSampleStatus::kOk:
      return "ok";
    case PlanSampleStatus::kNoPlan:
      return "no plan";
    case PlanSampleStatus::kBeforeStart:
      return "before start";
    case PlanSampleStatus::kExpired:
      return "expired";
    case PlanSampleStatus::kNonFinite:
      return "non-finite";
  }
  return "unknown";
}

/// The plan at one instant.
struct PlanSample {
  VecX x = VecX::Zero();
  VecU u = VecU::Zero();
  FeedbackGain K = FeedbackGain::Zero();
  bool has_gains = false;
  int knot = 0;        ///< the knot at or before t
  double alpha = 0.0;  ///< [-] position between knot and knot + 1
};

/// Samples `plan` at t_ns. Never reads outside the knots in use; kExpired and kBeforeStart
/// still fill `out` (clamped to the ends) so that a caller may hold the last plan's end.
template <int Knots>
[[nodiscard]] PlanSampleStatus samplePlan(const Plan<Knots>& plan, std::int64_t t_ns,
                                          PlanSample& out) noexcept {
  if (plan.id == 0 || plan.knots <= 0 || plan.knots > Knots || plan.dt_ns <= 0) {
    return PlanSampleStatus::kNoPlan;
  }
  PlanSampleStatus status = PlanSampleStatus::kOk;
  const std::int64_t offset = t_ns - plan.start_ns;
  int k = 0;
  double alpha = 0.0;
  if (offset < 0) {
    status = PlanSampleStatus::kBeforeStart;
  } else if (t_ns >= plan.endNs()) {
    status = PlanSampleStatus::kExpired;
    k = plan.knots - 1;
    alpha = 1.0;  // the last state knot, the last control
  } else {
    k = static_cast<int>(offset / plan.dt_ns);
    alpha = static_cast<double>(offset - static_cast<std::int64_t>(k) * plan.dt_ns) /
            static_cast<double>(plan.dt_ns);
  }
  const auto ks = static_cast<std::size_t>(k);
  const VecX& x0 = plan.x[ks];
  const VecX& x1 = plan.x[ks + 1];
  const VecU& u0 = plan.u[ks];
  const VecU& u1 = ks + 1 < static_cast<std::size_t>(plan.knots) ? plan.u[ks + 1] : u0;
  if (!x0.allFinite() || !x1.allFinite() || !u0.allFinite() || !u1.allFinite() ||
      (plan.has_gains && !plan.K[ks].allFinite())) {
    return PlanSampleStatus::kNonFinite;
  }
  out.x = (1.0 - alpha) * x0 + alpha * x1;
  out.u = (1.0 - alpha) * u0 + alpha * u1;
  out.has_gains = plan.has_gains;
  if (plan.has_gains) {
    out.K = plan.K[ks];
  } else {
    out.K.setZero();
  }
  out.knot = k;
  out.alpha = alpha;
  return status;
}

/// The measured state carried from t_ns to t_start_ns along `plan`: x_meas + x_plan(t_start) -
/// x_plan(t) (a plan solved from it starts where the arm will be); x_meas itself where the plan
/// does not cover both times.
template <int Knots>
[[nodiscard]] VecX predictAlongPlan(const Plan<Knots>& plan, std::int64_t t_ns,
                                    std::int64_t t_start_ns, const VecX& x_meas) noexcept {
  PlanSample now, then;
  VecX x0 = x_meas;
  if (samplePlan(plan, t_ns, now) == PlanSampleStatus::kOk &&
      samplePlan(plan, t_start_ns, then) == PlanSampleStatus::kOk) {
    x0 += then.x - now.x;
  }
  return x0;
}

}  // namespace planner::mpc
