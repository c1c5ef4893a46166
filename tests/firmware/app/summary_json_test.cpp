// The firmware's --json summary (firmware/app/firmware.hpp writeSummaryJson): every field the
// firmware issue names is there with the summary's value, and the kernel report agrees with rt/.

#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <string>

#include "firmware/app/firmware.hpp"
#include "firmware/setup/json.hpp"
#include "rt/rt_thread.hpp"

namespace {

using firmware::app::FirmwareSummary;
using firmware::setup::Json;

std::string written(const FirmwareSummary& s) {
  std::FILE* f = std::tmpfile();
  EXPECT_NE(f, nullptr);
  if (f == nullptr) return {};
  EXPECT_TRUE(firmware::app::writeSummaryJson(s, f));
  std::rewind(f);
  std::string text;
  for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) text.push_back(static_cast<char>(c));
  std::fclose(f);
  return text;
}

TEST(SummaryJson, HoldsEveryFieldTheIssueNames) {
  FirmwareSummary s;
  s.task = "circle";
  s.pulsation_mm = 3.0;
  s.mpc_rate_hz = 123.0;
  s.solver = firmware::app::MpcSolver::kRealTimeIteration;
  s.deadline_misses = 7;
  s.faults = "fri_quality@1.5";
  s.cycle_p50_us = 12.3456;  // written to 2 places, as it always was ("%.2f")
  const std::string text = written(s);
  const Json j = Json::parse(text);
  EXPECT_EQ(j.at("task"), "circle");
  EXPECT_EQ(j.at("mode"), "mpc_fc");
  EXPECT_EQ(j.at("solver"), "rti");
  EXPECT_DOUBLE_EQ(j.at("pulsation_mm").get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(j.at("mpc_rate_hz").get<double>(), 123.0);
  EXPECT_DOUBLE_EQ(j.at("control_cycle_us").at("p50").get<double>(), 12.35);
  EXPECT_EQ(j.at("deadline_misses"), 7);
  EXPECT_EQ(j.at("faults"), "fri_quality@1.5");
  EXPECT_EQ(j.at("rt_kernel"), false);
  EXPECT_EQ(j.at("idle_poll"), false);
  for (const char* key : {"rmse_path_m",
                          "rmse_force_n",
                          "max_force_n",
                          "mpc_solve_ms",
                          "offline_solve_s",
                          "offline_admm_iterations",
                          "allocations_after_init",
                          "receive_wait_us",
                          "log_records_dropped",
                          "completed",
                          "final_state",
                          "first_fault",
                          "tracking_samples",
                          "cycles",
                          "sim_seconds",
                          "planner",
                          "fri",
                          "ft",
                          "log_records_written",
                          "log_write_errors",
                          "log_records_capped",
                          "accept_any_source",
                          "error"}) {
    EXPECT_TRUE(j.contains(key)) << key << " missing in\n" << text;
  }
  EXPECT_EQ(j.begin().key(), "task");  // the issue's fields first, in the order written
}

// An error text is whatever the set-up or a link reported: quotes, newlines, backslashes and
// control characters must come back as they went in, in valid JSON.
TEST(SummaryJson, ErrorTextWithQuotesNewlinesAndBackslashesRoundTrips) {
  FirmwareSummary s;
  s.error = true;
  s.error_text = "FRI: cannot bind \"127.0.0.1:30200\"\n\tC:\\path\\ \x01 end";
  s.faults = "force_limit@1.0 \"quoted\"";
  const Json j = Json::parse(written(s));  // throws on invalid JSON
  EXPECT_EQ(j.at("error").get<std::string>(), s.error_text);
  EXPECT_EQ(j.at("faults").get<std::string>(), s.faults);
}

TEST(SummaryJson, ReportsTheLinkChecksCounters) {
  FirmwareSummary s;
  s.accept_any_source = true;
  s.fri.rejected = 3;
  s.fri.lost = 11;
  s.fri.gaps = 8;
  s.fri.duplicates = 12;
  s.fri.out_of_order = 13;
  s.fault = firmware::supervisor::Cause::kFtFrozen;
  s.fri.rejected_by_reason[static_cast<std::size_t>(firmware::link::FriRejection::kTimeJump)] = 2;
  s.fri.session_mismatches[static_cast<std::size_t>(
      firmware::link::FriSessionCheck::kWrongControlMode)] = 4;
  s.rdt.frozen = 1;
  s.rdt.status_warnings = 5;
  s.rdt.start_requests = 10;
  s.log_write_errors = 6;
  s.log_records_capped = 7;
  s.tare = firmware::control::TareCheck::kResidualTooLarge;
  const Json j = Json::parse(written(s));
  EXPECT_EQ(j.at("accept_any_source"), true);
  EXPECT_EQ(j.at("fri").at("rejected"), 3);
  EXPECT_EQ(j.at("fri").at("lost"), 11);
  EXPECT_EQ(j.at("fri").at("gaps"), 8);
  EXPECT_EQ(j.at("fri").at("duplicates"), 12);
  EXPECT_EQ(j.at("fri").at("out_of_order"), 13);
  EXPECT_EQ(j.at("first_fault"), "ft_frozen");
  EXPECT_EQ(j.at("fri").at("rejected_by_reason").at("robot time jump"), 2);
  EXPECT_EQ(j.at("fri").at("rejected_by_reason").at("no timestamp"), 0);
  EXPECT_EQ(j.at("fri").at("session_mismatches").at("control mode not JOINT_IMPEDANCE"), 4);
  EXPECT_EQ(j.at("ft").at("frozen"), 1);
  EXPECT_EQ(j.at("ft").at("status_warnings"), 5);
  EXPECT_EQ(j.at("ft").at("start_requests"), 10);
  EXPECT_EQ(j.at("ft").at("tare"), "free-air residual too large");
  EXPECT_EQ(j.at("log_write_errors"), 6);
  EXPECT_EQ(j.at("log_records_capped"), 7);
}

TEST(SummaryJson, ReportsTheRobotsViewOfTheAnswers) {
  FirmwareSummary s;
  s.robot_timing.answers = 1000;
  s.robot_timing.late_answers = 2;
  s.robot_timing.answer_gaps_over_timeout = 1;
  s.robot_timing.control_stalls = 5;
  s.robot_timing.wake_stalls = 3;
  s.robot_timing.robot_late = 4;
  s.robot_timing.max_answer_gap_ns = 7'250'000;
  s.robot_timing.max_robot_wait_ns = 2'500'000;
  s.answer_p99_us = 81.0;
  s.answer_p999_us = 640.0;
  firmware::app::LateAnswer e;
  e.t_ns = 12'345'678'000;
  e.state = static_cast<std::uint8_t>(firmware::supervisor::SupervisorState::kSettle);
  e.session = static_cast<std::uint8_t>(firmware::link::SessionState::kCommandingActive);
  e.answer_ns = 6'100'000;
  e.wait_ns = 5'900'000;
  e.robot_wait_ns = 20'000;
  s.late_answer_events = {e};
  s.late_answer_events_dropped = 1;
  const Json j = Json::parse(written(s));
  const Json& t = j.at("robot_timing");
  EXPECT_EQ(t.at("answer_us").at("samples"), 1000);
  EXPECT_DOUBLE_EQ(t.at("answer_us").at("p99").get<double>(), 81.0);
  EXPECT_DOUBLE_EQ(t.at("answer_us").at("p999").get<double>(), 640.0);
  EXPECT_DOUBLE_EQ(t.at("command_timeout_ms").get<double>(),
                   config::link::kRobotCommandTimeout * 1e3);
  EXPECT_EQ(t.at("late_answers"), 2);
  EXPECT_EQ(t.at("answer_gaps_over_timeout"), 1);
  EXPECT_EQ(t.at("control_stalls"), 5);
  EXPECT_EQ(t.at("wake_stalls"), 3);
  EXPECT_EQ(t.at("robot_late"), 4);
  EXPECT_DOUBLE_EQ(t.at("max_answer_gap_us").get<double>(), 7250.0);
  EXPECT_DOUBLE_EQ(t.at("max_robot_wait_us").get<double>(), 2500.0);
  EXPECT_EQ(t.at("late_answer_events_dropped"), 1);
  ASSERT_EQ(t.at("late_answer_events").size(), 1U);
  const Json& event = t.at("late_answer_events")[0];
  EXPECT_DOUBLE_EQ(event.at("t").get<double>(), 12.345678);
  EXPECT_EQ(event.at("state"), "settle");
  EXPECT_EQ(event.at("session"), "COMMANDING_ACTIVE");
  EXPECT_DOUBLE_EQ(event.at("answer_us").get<double>(), 6100.0);
  EXPECT_DOUBLE_EQ(event.at("wait_us").get<double>(), 5900.0);
  EXPECT_DOUBLE_EQ(event.at("robot_wait_us").get<double>(), 20.0);
}

TEST(SummaryJson, NonFiniteFiguresAreNull) {
  FirmwareSummary s;
  s.mpc_rate_hz = std::numeric_limits<double>::quiet_NaN();
  const Json j = Json::parse(written(s));
  EXPECT_TRUE(j.at("mpc_rate_hz").is_null());
}

TEST(SummaryJson, ReportsWhetherTheKernelIsPreemptRt) {
  FirmwareSummary s;
  s.rt_kernel = true;
  EXPECT_NE(written(s).find("\"rt_kernel\": true"), std::string::npos);
  // What a run reports comes from rt::isPreemptRt(), read here independently of the firmware.
  std::FILE* realtime = std::fopen("/sys/kernel/realtime", "r");
  const bool sys_says_rt = realtime != nullptr && std::fgetc(realtime) == '1';
  if (realtime != nullptr) std::fclose(realtime);
  if (sys_says_rt) {
    EXPECT_TRUE(rt::isPreemptRt());
  }
}

}  // namespace
