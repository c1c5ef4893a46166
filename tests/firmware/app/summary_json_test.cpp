// The firmware's --json summary (firmware/app/firmware.hpp writeSummaryJson): every field the
// firmware issue names is there with the summary's value, and the kernel report agrees with rt/.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "firmware/app/firmware.hpp"
#include "rt/rt_thread.hpp"

namespace {

using firmware::app::FirmwareSummary;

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
  s.deadline_misses = 7;
  s.faults = "fri_quality@1.5";
  const std::string j = written(s);
  for (const char* key :
       {"\"task\": \"circle\"", "\"mode\": \"mpc_fc\"", "\"pulsation_mm\": 3.000",
        "\"rmse_path_m\"", "\"rmse_force_n\"", "\"max_force_n\"", "\"mpc_rate_hz\": 123.00",
        "\"control_cycle_us\": {\"p50\"", "\"deadline_misses\": 7", "\"allocations_after_init\"",
        "\"log_records_dropped\"", "\"faults\": \"fri_quality@1.5\"", "\"rt_kernel\": false",
        "\"idle_poll\": false", "\"receive_wait_us\": {\"p50\""}) {
    EXPECT_NE(j.find(key), std::string::npos) << key << " missing in\n" << j;
  }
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
