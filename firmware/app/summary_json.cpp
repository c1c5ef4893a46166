// The firmware's run summary as JSON (the demo, the grid and the report read it): keys in the
// order written, numbers rounded to the precision they are measured to, strings escaped.

#include "config/link.hpp"
#include "config/time.hpp"
#include "firmware/app/firmware.hpp"
#include "firmware/setup/json.hpp"

namespace firmware::app {

namespace {
constexpr double kUsPerNs = 1e-3;
constexpr double kMsPerS = 1e3;
constexpr double kMsPerNs = 1e-6;
constexpr double nsToMs(std::int64_t ns) { return static_cast<double>(ns) * kMsPerNs; }
}  // namespace

bool writeSummaryJson(const FirmwareSummary& s, std::FILE* f) {
  using setup::rounded;
  setup::Json j;
  j["task"] = s.task;
  j["mode"] = toString(s.mode);
  j["solver"] = toString(s.solver);
  j["pulsation_mm"] = rounded(s.pulsation_mm, 3);
  j["rmse_path_m"] = rounded(s.stats.rmsePath(), 6);
  j["rmse_force_n"] = rounded(s.stats.rmseForce(), 6);
  j["max_force_n"] = rounded(s.stats.max_force, 4);
  j["mpc_rate_hz"] = rounded(s.mpc_rate_hz, 2);
  j["mpc_solve_ms"] = {{"p50", rounded(s.solve_p50_ms, 3)}, {"max", rounded(s.solve_max_ms, 3)}};
  j["offline_solve_s"] = rounded(s.offline_solve_s, 3);
  j["offline_admm_iterations"] = s.offline_admm_iterations;
  j["control_cycle_us"] = {{"p50", rounded(s.cycle_p50_us, 2)},
                           {"p99", rounded(s.cycle_p99_us, 2)},
                           {"max", rounded(s.cycle_max_us, 2)}};
  j["deadline_misses"] = s.deadline_misses;
  j["allocations_after_init"] = s.allocations_after_init;
  j["rt_kernel"] = s.rt_kernel;
  j["idle_poll"] = s.idle_poll;
  j["receive_wait_us"] = {{"p50", rounded(s.receive_wait_p50_us, 2)},
                          {"p99", rounded(s.receive_wait_p99_us, 2)},
                          {"max", rounded(s.receive_wait_max_us, 2)},
                          {"samples", s.receive_waits},
                          {"over_period", s.receive_waits_over_period}};
  const link::AnswerTimingCounters& timing = s.robot_timing;
  setup::Json late = setup::Json::array();
  for (const LateAnswer& e : s.late_answer_events) {
    late.push_back(
        {{"t", rounded(static_cast<double>(e.t_ns) * config::time::kSecondsPerNs, 6)},
         {"state", supervisor::toString(static_cast<supervisor::SupervisorState>(e.state))},
         {"session", link::toString(static_cast<link::SessionState>(e.session))},
         {"answer_us", rounded(static_cast<double>(e.answer_ns) * kUsPerNs, 1)},
         {"wait_us", rounded(static_cast<double>(e.wait_ns) * kUsPerNs, 1)},
         {"robot_wait_us", rounded(static_cast<double>(e.robot_wait_ns) * kUsPerNs, 1)}});
  }
  // What the robot sees: each answer from its message's kernel arrival stamp (counted while
  // commanding, link::AnswerTiming).
  j["robot_timing"] = {
      {"answer_us",
       {{"p50", rounded(s.answer_p50_us, 2)},
        {"p99", rounded(s.answer_p99_us, 2)},
        {"p999", rounded(s.answer_p999_us, 2)},
        {"max", rounded(s.answer_max_us, 2)},
        {"samples", timing.answers}}},
      {"messages", timing.messages},
      {"commanding", timing.commanding},
      {"command_timeout_ms", rounded(config::link::kRobotCommandTimeout * kMsPerS, 3)},
      {"late_answers", timing.late_answers},
      {"answer_gaps_over_timeout", timing.answer_gaps_over_timeout},
      {"max_answer_gap_us", rounded(static_cast<double>(timing.max_answer_gap_ns) * kUsPerNs, 1)},
      {"control_stalls", timing.control_stalls},
      {"wake_stalls", timing.wake_stalls},
      {"robot_late", timing.robot_late},
      {"max_robot_wait_us", rounded(static_cast<double>(timing.max_robot_wait_ns) * kUsPerNs, 1)},
      {"late_answer_events", late},
      {"late_answer_events_dropped", s.late_answer_events_dropped}};
  j["log_records_dropped"] = s.log_records_dropped;
  j["faults"] = s.faults;
  j["completed"] = s.completed;
  j["final_state"] = supervisor::toString(s.final_state);
  j["first_fault"] = supervisor::toString(s.fault);
  j["tracking_samples"] = s.stats.samples;
  j["cycles"] = s.cycles;
  j["sim_seconds"] = rounded(s.sim_seconds, 3);
  j["planner"] = {{"solves", s.planner.solves},
                  {"published", s.planner.published},
                  {"deadline", s.planner.deadline},
                  {"failed", s.planner.failed},
                  {"non_finite", s.planner.non_finite},
                  {"rejected", s.plans_rejected},
                  {"start_solves", s.planner.start_solves},
                  {"plan_delay_max_ms", rounded(nsToMs(s.planner.plan_delay_max_ns), 3)},
                  {"delay_clamped", s.planner.delay_clamped}};
  setup::Json rejected;
  for (std::size_t k = 1; k < link::kFriRejectionCount; ++k) {
    rejected[link::toString(static_cast<link::FriRejection>(k))] = s.fri.rejected_by_reason[k];
  }
  setup::Json mismatches;
  for (std::size_t k = 1; k < link::kFriSessionCheckCount; ++k) {
    mismatches[link::toString(static_cast<link::FriSessionCheck>(k))] = s.fri.session_mismatches[k];
  }
  j["fri"] = {{"received", s.fri.received},
              {"answered", s.fri.answered},
              {"late", s.fri.late},
              {"missed", s.fri.missed},
              {"lost", s.fri.lost},
              {"gaps", s.fri.gaps},
              {"duplicates", s.fri.duplicates},
              {"out_of_order", s.fri.out_of_order},
              {"malformed", s.fri.malformed},
              {"wrong_source", s.fri.wrong_source},
              {"receive_timeouts", s.receive_timeouts},
              {"rejected", s.fri.rejected},
              {"rejected_by_reason", rejected},
              {"session_mismatches", mismatches}};
  j["ft"] = {{"records", s.rdt.records},
             {"superseded", s.rdt.superseded},
             {"malformed", s.rdt.malformed},
             {"implausible", s.rdt.implausible},
             {"sequence_jumps", s.rdt.sequence_jumps},
             {"unconfirmed_faults", s.rdt.unconfirmed_faults},
             {"sequence_resyncs", s.rdt.sequence_resyncs},
             {"unhealthy", s.rdt.unhealthy},
             {"status_warnings", s.rdt.status_warnings},
             {"last_status", s.rdt.last_status},
             {"frozen", s.rdt.frozen},
             {"lossy_windows", s.rdt.lossy_windows},
             {"start_requests", s.rdt.start_requests},
             {"wrong_source", s.rdt.wrong_source},
             {"tare", control::toString(s.tare)},
             {"tare_residual_n", rounded(s.tare_residual_n, 4)}};
  j["accept_any_source"] = s.accept_any_source;
  const CoreCounters& c = s.core;
  j["core"] = {{"no_position", c.no_position},
               {"joints_rejected", c.joints_rejected},
               {"joints_implausible", c.joints_implausible},
               {"model_error_compensated", c.model_error_compensated},
               {"joint_resets", c.joint_resets},
               {"force_rejected", c.force_rejected},
               {"force_resets", c.force_resets},
               {"surface_rejected", c.surface_rejected},
               {"surface_gated", c.surface_gated},
               {"surface_restarts", c.surface_restarts},
               {"no_external_torque", c.no_external_torque},
               {"external_refused", c.external_refused},
               {"ft_disagreement_max_n", rounded(c.ft_disagreement_max, 4)},
               {"tangential_force_max_n", rounded(c.tangential_force_max, 4)},
               {"tool_torque_max_nm", rounded(c.tool_torque_max, 4)},
               {"motion_refused", c.motion_refused},
               {"law_holds", c.law_holds},
               {"retract_reanchors", c.retract_reanchors},
               {"plans",
                {{"offered", c.plans.offered},
                 {"accepted", c.plans.accepted},
                 {"empty", c.plans.empty},
                 {"not_newer", c.plans.not_newer},
                 {"refused_fixed", c.plans.refused_fixed},
                 {"old_state", c.plans.old_state},
                 {"too_early", c.plans.too_early},
                 {"too_late", c.plans.too_late},
                 {"feedback_too_old", c.plans.feedback_too_old},
                 {"handovers", c.plans.handovers},
                 {"early_handovers", c.plans.early_handovers},
                 {"arrivals_measured", c.plans.arrivals.measured},
                 {"arrivals_invalid", c.plans.arrivals.invalid},
                 {"arrival_longest_ms", rounded(nsToMs(c.plans.arrivals.longest_ns), 3)},
                 {"plan_delay_max_ms", rounded(nsToMs(c.plans.arrivals.delay_max_ns), 3)}}}};
  // Per joint: the cycles each limit of the command acted.
  j["limits"] = {{"q_cmd_band", c.command.band},    {"q_cmd_speed", c.command.speed},
                 {"q_cmd_accel", c.command.accel},  {"q_cmd_position", c.command.position},
                 {"torque_clamp", c.torque_clamps}, {"torque_rate", c.torque_rate_clamps}};
  j["log_records_written"] = s.log_records_written;
  j["log_write_errors"] = s.log_write_errors;
  j["log_records_capped"] = s.log_records_capped;
  j["error"] = s.error_text;
  return setup::writeJson(j, f);
}

}  // namespace firmware::app
