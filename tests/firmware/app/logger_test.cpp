// The CSV logger (firmware/app/logger): the file's size cap and failed writes are counted, row by
// row, never hidden and never waited for by the control thread (which only pushes to the ring).

#include "firmware/app/logger.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

namespace {

using firmware::app::csvHeader;
using firmware::app::Logger;
using firmware::app::LogRecord;
using firmware::app::LogRing;

std::string tempPath(const char* name) {
  return ::testing::TempDir() + "/logger_" + std::to_string(::getpid()) + "_" + name + ".csv";
}

void push(LogRing& ring, int count) {
  for (int k = 0; k < count; ++k) {
    LogRecord r;
    r.t_ns = k * 1'000'000;
    ASSERT_TRUE(ring.try_push(r));
  }
}

TEST(Logger, RowsPastTheSizeCapAreCountedNotWritten) {
  const auto ring = std::make_unique<LogRing>();
  const std::string path = tempPath("cap");
  const std::size_t header = std::strlen(csvHeader());
  {
    // One byte of room after the header: the first row goes in whole, the rest are capped.
    Logger logger(path, header + 1);
    push(*ring, 10);
    EXPECT_EQ(logger.drain(*ring), 10U);
    EXPECT_EQ(logger.written(), 1U);
    EXPECT_EQ(logger.capped(), 9U);
    EXPECT_EQ(logger.writeErrors(), 0U);
    EXPECT_GT(logger.bytes(), header + 1);
    EXPECT_EQ(std::filesystem::file_size(path), logger.bytes());  // flushed per drain
    push(*ring, 3);
    (void)logger.drain(*ring);
    EXPECT_EQ(logger.capped(), 12U);
  }
  // Exactly one row below the header in the file.
  std::FILE* f = std::fopen(path.c_str(), "r");
  ASSERT_NE(f, nullptr);
  int lines = 0;
  for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) lines += c == '\n' ? 1 : 0;
  std::fclose(f);
  EXPECT_EQ(lines, 2);
  std::filesystem::remove(path);
}

TEST(Logger, WritesOnAFullDiskAreCountedAsErrors) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const auto ring = std::make_unique<LogRing>();
  Logger logger("/dev/full");  // every write fails with ENOSPC
  push(*ring, 5);
  EXPECT_EQ(logger.drain(*ring), 5U);
  EXPECT_EQ(logger.written(), 0U);
  EXPECT_EQ(logger.writeErrors(), 5U);
  push(*ring, 2);
  (void)logger.drain(*ring);
  EXPECT_EQ(logger.writeErrors(), 7U);
}

TEST(Logger, WithinTheCapEveryRowIsWritten) {
  const auto ring = std::make_unique<LogRing>();
  const std::string path = tempPath("plain");
  Logger logger(path);
  push(*ring, 100);
  (void)logger.drain(*ring);
  EXPECT_EQ(logger.written(), 100U);
  EXPECT_EQ(logger.capped(), 0U);
  EXPECT_EQ(std::filesystem::file_size(path), logger.bytes());
  std::filesystem::remove(path);
}

}  // namespace
