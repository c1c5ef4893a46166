#pragma once
// Absolute-deadline periodic loop. The core is waitNext(), called from the caller's own thread
// (the firmware keeps its loop and its policy: priority, affinity and what to do on an overrun
// are not the loop's business); run(body) is a convenience built on it. Deadlines are absolute
// (t0 + k period), so the period never drifts with the body's time or the wake-up latency.
// When the body overruns past one or more deadlines those periods are skipped and counted, so an
// overrun is never followed by a catch-up burst of back-to-back cycles.
//
// The clock is a template parameter: PosixClock sleeps with clock_nanosleep(TIMER_ABSTIME) on a
// chosen clock id; tests inject a fake clock to make the timing deterministic.

#include <time.h>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "rt/latency_histogram.hpp"

namespace rt {

/// Time in [ns] on a POSIX clock, sleeping to absolute deadlines.
class PosixClock {
 public:
  /// Throws std::system_error if the clock cannot be read or cannot be slept on with
  /// TIMER_ABSTIME (e.g. CLOCK_MONOTONIC_RAW).
  explicit PosixClock(clockid_t id = CLOCK_MONOTONIC);

  [[nodiscard]] std::int64_t now() const noexcept;
  /// Sleeps until deadline_ns [ns] on this clock, retrying on EINTR. Returns 0 or an errno value.
  [[nodiscard]] int sleepUntil(std::int64_t deadline_ns) const noexcept;
  [[nodiscard]] clockid_t id() const noexcept { return id_; }

 private:
  clockid_t id_;
};

enum class CycleStatus : std::uint8_t {
  kOnTime,      ///< the previous body ended before this cycle's deadline
  kOverrun,     ///< the previous body ended past one or more deadlines; they were skipped
  kClockError,  ///< the sleep failed (errno in Cycle::error); the loop should stop
};

/// One wake-up of the loop.
struct Cycle {
  CycleStatus status = CycleStatus::kOnTime;
  std::uint64_t index = 0;       ///< [-] k of the deadline t0 + k period (counts skipped ones)
  std::int64_t deadline_ns = 0;  ///< [ns] the deadline slept to
  std::int64_t wake_ns = 0;      ///< [ns] the actual wake-up
  std::uint64_t skipped = 0;     ///< [-] periods skipped before this one (overrun)
  int error = 0;                 ///< errno of a kClockError
};

enum class LoopControl : std::uint8_t { kContinue, kStop };

/// Bins: 1 us bins of both histograms. Clock: now() -> ns and sleepUntil(ns) -> errno, noexcept.
template <std::size_t Bins, class Clock = PosixClock>
class PeriodicLoop {
 public:
  using Histogram = LatencyHistogram<Bins>;

  /// period_ns [ns] > 0, else std::invalid_argument. A wake-up or body time >= one period
  /// counts as a miss in its histogram.
  explicit PeriodicLoop(std::int64_t period_ns, Clock clock = Clock{})
      : clock_(std::move(clock)),
        period_ns_(period_ns),
        wake_latency_(period_ns),
        compute_time_(period_ns) {
    if (period_ns <= 0) throw std::invalid_argument("PeriodicLoop: period must be positive");
  }

  /// Sets the first deadline to first_deadline_ns [ns]; start() uses now + one period.
  void start(std::int64_t first_deadline_ns) noexcept {
    next_ns_ = first_deadline_ns;
    index_ = 0;
    in_cycle_ = false;
  }
  void start() noexcept { start(clock_.now() + period_ns_); }

  /// Records the time of the body that just ran (unless this is the first call after start()),
  /// skips the deadlines already past, sleeps to the next one and records the wake-up latency.
  Cycle waitNext() noexcept {
    Cycle c;
    const std::int64_t now = clock_.now();
    if (in_cycle_) endCycle(now);
    if (now >= next_ns_) {
      // Deadlines at or before now are gone: waking for them now would be a burst.
      const auto skipped = static_cast<std::uint64_t>((now - next_ns_) / period_ns_) + 1;
      next_ns_ += static_cast<std::int64_t>(skipped) * period_ns_;
      index_ += skipped;
      skipped_ += skipped;
      ++overruns_;
      c.status = CycleStatus::kOverrun;
      c.skipped = skipped;
    }
    if (const int err = clock_.sleepUntil(next_ns_); err != 0) {
      c.status = CycleStatus::kClockError;
      c.error = err;
      return c;
    }
    c.wake_ns = clock_.now();
    c.deadline_ns = next_ns_;
    c.index = index_;
    wake_latency_.record(c.wake_ns - next_ns_);
    wake_ns_ = c.wake_ns;
    in_cycle_ = true;
    ++cycles_;
    ++index_;
    next_ns_ += period_ns_;
    return c;
  }

  /// Runs body(const Cycle&) or body() every period until it returns LoopControl::kStop or the
  /// clock fails; returns the last cycle.
  template <class Body>
  Cycle run(Body&& body) {
    start();
    for (;;) {
      const Cycle c = waitNext();
      if (c.status == CycleStatus::kClockError) return c;
      LoopControl control;
      if constexpr (std::is_invocable_v<Body&, const Cycle&>) {
        control = body(c);
      } else {
        control = body();
      }
      if (control == LoopControl::kStop) {
        endCycle(clock_.now());
        return c;
      }
    }
  }

  [[nodiscard]] std::int64_t period() const noexcept { return period_ns_; }
  [[nodiscard]] std::uint64_t cycles() const noexcept { return cycles_; }      ///< wake-ups
  [[nodiscard]] std::uint64_t overruns() const noexcept { return overruns_; }  ///< late bodies
  [[nodiscard]] std::uint64_t skippedPeriods() const noexcept { return skipped_; }
  /// [ns] actual wake - deadline, per cycle.
  [[nodiscard]] const Histogram& wakeLatency() const noexcept { return wake_latency_; }
  /// [ns] body end - wake, per cycle.
  [[nodiscard]] const Histogram& computeTime() const noexcept { return compute_time_; }
  [[nodiscard]] const Clock& clock() const noexcept { return clock_; }

 private:
  void endCycle(std::int64_t now) noexcept {
    compute_time_.record(now - wake_ns_);
    in_cycle_ = false;
  }

  Clock clock_;
  std::int64_t period_ns_;
  std::int64_t next_ns_ = 0;  // [ns] the next deadline
  std::int64_t wake_ns_ = 0;  // [ns] the last wake-up
  bool in_cycle_ = false;     // a body is running (its time not recorded yet)
  std::uint64_t index_ = 0;
  std::uint64_t cycles_ = 0;
  std::uint64_t overruns_ = 0;
  std::uint64_t skipped_ = 0;
  Histogram wake_latency_;
  Histogram compute_time_;
};

}  // namespace rt
