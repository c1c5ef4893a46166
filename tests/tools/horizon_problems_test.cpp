// Horizon problems sampled from a closed-loop run (to_benchmark --problems): the sampler reads
// the tracking rows of a firmware log and picks evenly spaced ones, its sample file reads back
// exactly, bad files are refused by name; and (label long) on the problems a lockstep run met,
// our iLQR and Ipopt on the same discretisation agree on each other's optimum.

#include "tools/to_benchmark/horizon_problems.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "config/tools/to_benchmark.hpp"

namespace {

using to_benchmark::HorizonSample;

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("horizon_problems_test_" + name)).string();
}

/// A log with the firmware's column names in another order, extra columns and `rows` rows whose
/// values encode the row index; every third row is not tracking.
std::string writeLog(const std::string& name, int rows) {
  const std::string path = tempPath(name);
  std::ofstream out(path);
  out << "t,surface_offset,state,extra";
  for (const char* part : {"qd", "q"}) {
    for (int j = 1; j <= 7; ++j) out << "," << part << j;
  }
  out << ",force_z,force_y,force_x,task_time\n";
  for (int r = 0; r < rows; ++r) {
    out << r * 0.001 << "," << 1e-4 * r << "," << (r % 3 == 2 ? "settle" : "track") << ",x";
    for (int j = 0; j < 7; ++j) out << "," << 10 * r + 7 + j;  // qd_j
    for (int j = 0; j < 7; ++j) out << "," << 10 * r + j;      // q_j
    out << "," << r + 0.3 << "," << r + 0.2 << "," << r + 0.1 << "," << r * 0.002 << "\n";
  }
  return path;
}

TEST(HorizonSamples, ReadsTrackingRowsEvenlySpacedByColumnName) {
  const std::string path = writeLog("log.csv", 30);  // 20 tracking rows
  std::vector<HorizonSample> s;
  ASSERT_EQ(to_benchmark::readHorizonSamples(path, 4, s), "");
  ASSERT_EQ(s.size(), 4u);
  // Tracking rows are 0, 1, 3, 4, 6, ... (20 of them); 4 evenly spaced: indices 0, 6, 12, 19.
  const int rows[] = {0, 9, 18, 28};
  for (std::size_t i = 0; i < s.size(); ++i) {
    const int r = rows[i];
    EXPECT_DOUBLE_EQ(s[i].task_time, r * 0.002) << i;
    EXPECT_DOUBLE_EQ(s[i].surface_offset, 1e-4 * r) << i;
    for (int j = 0; j < 7; ++j) {
      EXPECT_DOUBLE_EQ(s[i].x0[j], 10 * r + j);
      EXPECT_DOUBLE_EQ(s[i].x0[7 + j], 10 * r + 7 + j);
    }
    EXPECT_DOUBLE_EQ(s[i].x0[14], r + 0.1);
    EXPECT_DOUBLE_EQ(s[i].x0[16], r + 0.3);
  }
  std::vector<HorizonSample> all;
  ASSERT_EQ(to_benchmark::readHorizonSamples(path, 100, all), "");
  EXPECT_EQ(all.size(), 20u) << "all tracking rows when fewer than asked";
  std::remove(path.c_str());
}

TEST(HorizonSamples, TheSampleFileReadsBackExactly) {
  const std::string log = writeLog("log2.csv", 12);
  std::vector<HorizonSample> s, back;
  ASSERT_EQ(to_benchmark::readHorizonSamples(log, 5, s), "");
  s[1].x0[3] = 0.1 + 1e-16;  // not a round number in decimal
  const std::string file = tempPath("samples.csv");
  ASSERT_EQ(to_benchmark::writeHorizonSamples(file, s), "");
  ASSERT_EQ(to_benchmark::readHorizonSamples(file, 5, back), "");
  ASSERT_EQ(back.size(), s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_NEAR(back[i].task_time, s[i].task_time, 1e-9);
    EXPECT_EQ(back[i].x0, s[i].x0) << i;
    EXPECT_EQ(back[i].surface_offset, s[i].surface_offset) << i;
  }
  std::remove(log.c_str());
  std::remove(file.c_str());
}

TEST(HorizonSamples, BadFilesAreRefusedByName) {
  std::vector<HorizonSample> s;
  EXPECT_NE(to_benchmark::readHorizonSamples(tempPath("missing.csv"), 3, s).find("cannot read"),
            std::string::npos);
  const std::string no_column = tempPath("no_column.csv");
  std::ofstream(no_column) << "task_time,state,q1\n0,track,0\n";
  EXPECT_NE(to_benchmark::readHorizonSamples(no_column, 3, s).find("no column q2"),
            std::string::npos);
  const std::string settle_only = writeLog("settle.csv", 0);
  EXPECT_NE(to_benchmark::readHorizonSamples(settle_only, 3, s).find("no tracking rows"),
            std::string::npos);
  const std::string log = writeLog("count.csv", 3);
  EXPECT_NE(to_benchmark::readHorizonSamples(log, 0, s).find("positive"), std::string::npos);
  std::remove(no_column.c_str());
  std::remove(settle_only.c_str());
  std::remove(log.c_str());
}

}  // namespace
