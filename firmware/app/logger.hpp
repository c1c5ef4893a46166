#pragma once
// The logger thread: drains the control thread's ring of LogRecords into a CSV file (one row per
// control cycle, the columns of csvHeader()). The control thread counts what it could not push
// (a full ring); the logger counts rows it could not write (a full disk, an I/O error: each
// drain is flushed, so a failure is charged to the rows of that drain) and rows past the file's
// size cap. Not real-time: it may block on disk, the control thread never waits for it.

#include <atomic>
#include <cstddef>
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
/// One record as a CSV row (with its newline): the bytes written, or -1 on an I/O error.
long writeCsvRow(const LogRecord& record, std::FILE* out) noexcept;

class Logger {
 public:
  /// Opens `path` for writing ("" = no file: records are drained and dropped, counted as
  /// discarded). Throws setup::SetupError (kIo) when the file cannot be created.
  explicit Logger(const std::string& path, std::size_t max_bytes = config::firmware::kLogMaxBytes);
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
  /// Records not written because the file reached its size cap.
  [[nodiscard]] std::uint64_t capped() const noexcept { return capped_; }
  /// [B] written to the file so far (header included).
  [[nodiscard]] std::size_t bytes() const noexcept { return bytes_; }

 private:
  std::FILE* file_ = nullptr;
  std::unique_ptr<char[]> buffer_;
  std::size_t max_bytes_;
  std::size_t bytes_ = 0;
  std::uint64_t written_ = 0;
  std::uint64_t write_errors_ = 0;
  std::uint64_t discarded_ = 0;
  std::uint64_t capped_ = 0;
};

}  // namespace firmware::app
