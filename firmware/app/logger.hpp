#pragma once
// The logger thread: drains the control thread's ring of LogRecords into a CSV file (one row per
// control cycle, the columns of csvHeader()). The control thread counts what it could not push
// (a full ring); the logger counts rows it could not write. Not real-time: it may block on disk.

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "config/firmware.hpp"
#include "firmware/app/handoff.hpp"
#include "rt/spsc_ring.hpp"

namespace firmware::app {

using LogRing = rt::SpscRing<LogRecord, config::firmware::kLogRingCapacity>;

/// The CSV header line (with its newline).
[[nodiscard]] const char* csvHeader() noexcept;
/// One record as a CSV row (with its newline); false on an I/O error.
bool writeCsvRow(const LogRecord& record, std::FILE* out) noexcept;

class Logger {
 public:
  /// Opens `path` for writing ("" = no file: records are drained and dropped, counted as
  /// discarded). Throws setup::SetupError (kIo) when the file cannot be created.
  explicit Logger(const std::string& path);
  ~Logger();
  Logger(const Logger&) = delete;
  Logger& operator=(const Logger&) = delete;

  /// Writes every record in the ring; returns how many it took.
  std::uint64_t drain(LogRing& ring) noexcept;
  /// Thread body: drains every config::firmware::kLoggerDrainPeriod until `stop`, then once
  /// more, and flushes.
  void run(LogRing& ring, const std::atomic<bool>& stop) noexcept;

  [[nodiscard]] std::uint64_t written() const noexcept { return written_; }
  [[nodiscard]] std::uint64_t writeErrors() const noexcept { return write_errors_; }
  [[nodiscard]] std::uint64_t discarded() const noexcept { return discarded_; }

 private:
  std::FILE* file_ = nullptr;
  std::unique_ptr<char[]> buffer_;
  std::uint64_t written_ = 0;
  std::uint64_t write_errors_ = 0;
  std::uint64_t discarded_ = 0;
};

}  // namespace firmware::app
