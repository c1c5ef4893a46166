#pragma once
// The JSON the firmware and the tools write after a run and read before one (summaries, scores),
// on nlohmann-json: strings escaped (error texts with quotes, newlines, backslashes stay valid
// JSON), keys in the order written, non-finite numbers as null. Set-up and after-run code only:
// it allocates; never on a control or planner loop (the wire codecs stay ours, fixed-size).

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

namespace firmware::setup {

/// A JSON value whose object keys keep the order they were written in.
using Json = nlohmann::ordered_json;

/// `value` rounded to `decimals` places: the precision each summary field has always had
/// ("%.3f" -> rounded(x, 3)); non-finite values as they are (written as null).
[[nodiscard]] inline double rounded(double value, int decimals) noexcept {
  const double scale = std::pow(10.0, decimals);
  const double scaled = std::round(value * scale) / scale;
  return std::isfinite(scaled) ? scaled : value;
}

/// `value` to `digits` significant digits ("%.9g" -> significant(x, 9)).
[[nodiscard]] inline double significant(double value, int digits) noexcept {
  if (!std::isfinite(value) || value == 0.0) return value;
  return rounded(value, digits - 1 - static_cast<int>(std::floor(std::log10(std::fabs(value)))));
}

/// Writes `json` with a two-space indent and a final newline. False on I/O error.
inline bool writeJson(const Json& json, std::FILE* out) {
  const std::string text = json.dump(2) + "\n";
  return std::fwrite(text.data(), 1, text.size(), out) == text.size() && std::ferror(out) == 0;
}

/// Writes `json` to the file at `path` (replaced). False if it cannot be opened or written.
inline bool writeJsonFile(const Json& json, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  const bool ok = writeJson(json, f);
  return std::fclose(f) == 0 && ok;
}

}  // namespace firmware::setup
