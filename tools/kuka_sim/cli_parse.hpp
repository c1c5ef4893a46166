#pragma once
// Command-line value parsers shared by the simulator's option readers (faults.cpp, options.cpp):
// each returns an error text naming the option, empty on success, and leaves `out` unchanged on
// error. Set-up code: allocates (the error text).

#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

namespace kuka_sim::cli {

template <class T>
[[nodiscard]] std::string parseNumber(std::string_view name, std::string_view text, T& out) {
  T value{};
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc{} || ptr != end || text.empty()) {
    return std::string(name) + ": not a number: '" + std::string(text) + "'";
  }
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(value)) return std::string(name) + ": not finite";
  }
  out = value;
  return {};
}

/// A number in [lo, hi].
template <class T>
[[nodiscard]] std::string parseInRange(std::string_view name, std::string_view text, T lo, T hi,
                                       T& out) {
  T value{};
  std::string error = parseNumber(name, text, value);
  if (error.empty() && (value < lo || value > hi)) {
    error = std::string(name) + ": not in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  }
  if (error.empty()) out = value;
  return error;
}

[[nodiscard]] inline std::string parseRate(std::string_view name, std::string_view text,
                                           double& out) {
  return parseInRange(name, text, 0.0, 1.0, out);
}

[[nodiscard]] inline std::string parseTime(std::string_view name, std::string_view text,
                                           double& out) {
  double value = 0.0;
  std::string error = parseNumber(name, text, value);
  if (error.empty() && value < 0.0) error = std::string(name) + ": negative time";
  if (error.empty()) out = value;
  return error;
}

[[nodiscard]] inline std::string parseOptionalTime(std::string_view name, std::string_view text,
                                                   std::optional<double>& out) {
  double value = 0.0;
  std::string error = parseTime(name, text, value);
  if (error.empty()) out = value;
  return error;
}

/// Exactly N comma-separated finite numbers ("1,2,3").
template <std::size_t N>
[[nodiscard]] std::string parseList(std::string_view name, std::string_view text,
                                    std::array<double, N>& out) {
  std::array<double, N> values{};
  for (std::size_t i = 0; i < N; ++i) {
    const std::size_t comma = text.find(',');
    if ((comma == std::string_view::npos) != (i + 1 == N)) {
      return std::string(name) + ": needs " + std::to_string(N) + " comma-separated values";
    }
    if (std::string error = parseNumber(name, text.substr(0, comma), values[i]); !error.empty()) {
      return error;
    }
    if (comma != std::string_view::npos) text = text.substr(comma + 1);
  }
  out = values;
  return {};
}

}  // namespace kuka_sim::cli
