#include "rt/periodic_loop.hpp"

#include <cerrno>
#include <system_error>

namespace rt {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

timespec toTimespec(std::int64_t ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(ns % kNsPerS);
  return ts;
}

}  // namespace

PosixClock::PosixClock(clockid_t id) : id_(id) {
  timespec ts{};
  if (clock_gettime(id_, &ts) != 0) {
    throw std::system_error(errno, std::generic_category(), "PosixClock: clock_gettime");
  }
  // A deadline in the past returns at once; an unsupported clock fails here, not in the loop.
  const timespec past{};
  if (const int err = clock_nanosleep(id_, TIMER_ABSTIME, &past, nullptr); err != 0) {
    throw std::system_error(err, std::generic_category(), "PosixClock: clock_nanosleep");
  }
}

std::int64_t PosixClock::now() const noexcept {
  timespec ts{};
  clock_gettime(id_, &ts);  // cannot fail: the id was checked in the constructor
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

int PosixClock::sleepUntil(std::int64_t deadline_ns) const noexcept {
  const timespec deadline = toTimespec(deadline_ns);
  int err = 0;
  // With TIMER_ABSTIME a retry after a signal sleeps to the same deadline (no drift).
  do {
    err = clock_nanosleep(id_, TIMER_ABSTIME, &deadline, nullptr);
  } while (err == EINTR);
  return err;
}

}  // namespace rt
