#pragma once
// Time conversions for every room but rt/ (which knows nothing of config/ and keeps its own):
// nanoseconds, the clocks' and the wire's unit, and seconds, the configuration's. Not settings:
// one definition of each conversion, so that the sites that must agree to the bit do. Each
// keeps the arithmetic its sites had (a product with 1e-9 and a quotient by 1e9 differ in the
// last bit for some values, and a lockstep run is compared byte for byte).

#include <cstdint>

namespace config::time {

inline constexpr std::int64_t kNsPerSecond = 1'000'000'000;
inline constexpr std::int64_t kNsPerMs = 1'000'000;
/// [s/ns] for the sites that scale by the product, double(ns) * kSecondsPerNs.
inline constexpr double kSecondsPerNs = 1e-9;

/// [ns] of a time in seconds, rounded to the nearest nanosecond (plans, the supervisor).
[[nodiscard]] constexpr std::int64_t secondsToNs(double seconds) noexcept {
  return static_cast<std::int64_t>(seconds * static_cast<double>(kNsPerSecond) +
                                   (seconds >= 0 ? 0.5 : -0.5));
}

/// [ns] of a time in seconds, truncated toward zero: static_cast<int64_t>(seconds * 1e9)
/// (timeouts and periods of the links, the simulator).
[[nodiscard]] constexpr std::int64_t secondsToNsTruncated(double seconds) noexcept {
  return static_cast<std::int64_t>(seconds * static_cast<double>(kNsPerSecond));
}

/// [s] of a duration in nanoseconds, by the quotient ns / 1e9 (correctly rounded).
[[nodiscard]] constexpr double nsToSeconds(std::int64_t ns) noexcept {
  return static_cast<double>(ns) / static_cast<double>(kNsPerSecond);
}

/// [ns] of one period at `rate_hz` [Hz], truncated: static_cast<int64_t>(1e9 / rate_hz); 0 for a
/// rate that is not positive.
[[nodiscard]] constexpr std::int64_t periodNs(double rate_hz) noexcept {
  return rate_hz > 0 ? static_cast<std::int64_t>(static_cast<double>(kNsPerSecond) / rate_hz) : 0;
}

}  // namespace config::time
