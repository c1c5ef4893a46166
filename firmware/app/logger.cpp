#include "firmware/app/logger.hpp"

#include <time.h>

#include <cerrno>
#include <cstring>
#include <limits>

#include "config/time.hpp"
#include "firmware/link/fri_messages.hpp"
#include "firmware/setup/setup_error.hpp"
#include "firmware/supervisor/supervisor.hpp"

namespace firmware::app {

namespace {

/// [B] stdio buffer of the log file.
constexpr std::size_t kFileBufferBytes = std::size_t{1} << 20;
using config::time::kNsPerSecond;
using config::time::kSecondsPerNs;
constexpr double kUsPerNs = 1e-3;

template <std::size_t N>
long writeArray(const std::array<double, N>& values, std::FILE* out) noexcept {
  long bytes = 0;
  for (const double v : values) bytes += std::fprintf(out, ",%.9g", v);
  return bytes;
}

}  // namespace

const char* csvHeader() noexcept {
  return "t,task_time,state,cause,session,quality,plan_status,law_status,ft_fresh,"
         "torque_limited,q1,q2,q3,q4,q5,q6,q7,qd1,qd2,qd3,qd4,qd5,qd6,qd7,"
         "q_cmd1,q_cmd2,q_cmd3,q_cmd4,q_cmd5,q_cmd6,q_cmd7,"
         "tau_cmd1,tau_cmd2,tau_cmd3,tau_cmd4,tau_cmd5,tau_cmd6,tau_cmd7,"
         "force_x,force_y,force_z,normal_force,force_desired,force_plan_x,force_plan_y,force_plan_"
         "z,"
         "tip_x,tip_y,tip_z,"
         "tip_ref_x,tip_ref_y,tip_ref_z,surface_offset,plan_id,plan_age,compute_us,queued_us,"
         "cmd_band,cmd_rate,cmd_position,torque_joints,answer_us,robot_wait_us,path_correction\n";
}

long writeCsvRow(const LogRecord& r, std::FILE* out) noexcept {
  namespace sv = supervisor;
  long bytes = 0;
  bytes += std::fprintf(out, "%.6f,%.6f,%s,%s,%s,%s,%u,%u,%d,%d",
                        static_cast<double>(r.t_ns) * kSecondsPerNs,
                        static_cast<double>(r.task_time_ns) * kSecondsPerNs,
                        sv::toString(static_cast<sv::SupervisorState>(r.state)),
                        sv::toString(static_cast<sv::Cause>(r.cause)),
                        link::toString(static_cast<link::SessionState>(r.session)),
                        link::toString(static_cast<link::ConnectionQuality>(r.quality)),
                        static_cast<unsigned>(r.plan_status), static_cast<unsigned>(r.law_status),
                        r.ft_fresh ? 1 : 0, r.torque_limited ? 1 : 0);
  bytes += writeArray(r.q, out);
  bytes += writeArray(r.qd, out);
  bytes += writeArray(r.q_cmd, out);
  bytes += writeArray(r.tau_cmd, out);
  bytes += writeArray(r.force, out);
  bytes += std::fprintf(out, ",%.9g,%.9g", r.normal_force, r.force_desired);
  bytes += writeArray(r.force_plan, out);
  bytes += writeArray(r.tip, out);
  bytes += writeArray(r.tip_ref, out);
  bytes += std::fprintf(out, ",%.9g", r.surface_offset);
  const double queued_us = r.queued_ns >= 0 ? static_cast<double>(r.queued_ns) * kUsPerNs
                                            : std::numeric_limits<double>::quiet_NaN();
  const auto us_or_nan = [](std::int64_t ns) {
    return ns >= 0 ? static_cast<double>(ns) * kUsPerNs : std::numeric_limits<double>::quiet_NaN();
  };
  bytes +=
      std::fprintf(out, ",%llu,%.6f,%.3f,%.3f,%u,%u,%u,%u,%.3f,%.3f,%.6g\n",
                   static_cast<unsigned long long>(r.plan_id),
                   static_cast<double>(r.plan_age_ns) * kSecondsPerNs,
                   static_cast<double>(r.compute_ns) * kUsPerNs, queued_us,
                   static_cast<unsigned>(r.cmd_band), static_cast<unsigned>(r.cmd_rate),
                   static_cast<unsigned>(r.cmd_position), static_cast<unsigned>(r.torque_joints),
                   us_or_nan(r.answer_ns), us_or_nan(r.robot_wait_ns), r.path_correction);
  return std::ferror(out) == 0 ? bytes : -1;
}

Logger::Logger(const std::string& path, std::size_t max_bytes) : max_bytes_(max_bytes) {
  if (path.empty()) return;
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    throw setup::SetupError(setup::SetupFault::kIo, "log file",
                            std::string("cannot write: ") + std::strerror(errno), path);
  }
  buffer_ = std::make_unique<char[]>(kFileBufferBytes);
  std::setvbuf(file_, buffer_.get(), _IOFBF, kFileBufferBytes);
  if (std::fputs(csvHeader(), file_) >= 0) bytes_ = std::strlen(csvHeader());
}

Logger::~Logger() {
  if (file_ != nullptr) std::fclose(file_);
}

std::uint64_t Logger::drain(LogRing& ring) noexcept {
  std::uint64_t taken = 0;
  std::uint64_t rows = 0;  // put in the stdio buffer by this drain
  LogRecord record;
  while (ring.try_pop(record)) {
    ++taken;
    if (file_ == nullptr) {
      ++discarded_;
      continue;
    }
    if (bytes_ >= max_bytes_) {
      ++capped_;
      continue;
    }
    const long size = writeCsvRow(record, file_);
    if (size >= 0) {
      ++rows;
      bytes_ += static_cast<std::size_t>(size);
    } else {
      ++write_errors_;
      std::clearerr(file_);
    }
  }
  // Flushed per drain: a full disk shows at once, charged to the rows it lost.
  if (rows > 0 && std::fflush(file_) != 0) {
    write_errors_ += rows;
    std::clearerr(file_);
  } else {
    written_ += rows;
  }
  return taken;
}

void Logger::run(LogRing& ring, const std::atomic<bool>& stop) noexcept {
  const auto period = config::time::secondsToNsTruncated(config::firmware::kLoggerDrainPeriod);
  while (!stop.load(std::memory_order_acquire)) {
    (void)drain(ring);
    timespec t{static_cast<time_t>(period / kNsPerSecond),
               static_cast<long>(period % kNsPerSecond)};
    ::nanosleep(&t, nullptr);
  }
  (void)drain(ring);
}

}  // namespace firmware::app
