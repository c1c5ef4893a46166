#pragma once
// The one command-line parser of the firmware and the tools, on CLI11: "--name value" and
// "--name=value", flags, "-h"/"--help", an unknown option or a missing value named in the error.
// Each option's value goes to the caller's parser, which checks it (range, format) and returns
// an error text naming the option, so every program keeps its own checks and messages. Set-up
// code only (allocates, CLI11 throws inside): never on a control or planner loop.
//
//   setup::CommandLine cl;
//   cl.option("--duration", [&](std::string_view v) { return parseDuration(v, out); });
//   cl.flag("--quiet", [&] { quiet = true; });
//   const std::string error = cl.parse(setup::tokens(argc, argv));
//   if (const auto status = setup::finish("demo", error, cl.help(), usage())) return *status;

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "rt/udp_socket.hpp"

namespace CLI {
class App;
}

namespace firmware::setup {

/// Exit statuses of the command line itself: --help, and a bad command line.
inline constexpr int kExitHelp = 0;
inline constexpr int kExitUsage = 2;

/// Checks one value and stores it: an error text naming the option, empty on success.
using ValueParser = std::function<std::string(std::string_view value)>;

class CommandLine {
 public:
  CommandLine();
  ~CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;
  CommandLine(CommandLine&&) = delete;
  CommandLine& operator=(CommandLine&&) = delete;

  /// An option with a value ("--name" or "--name,-n"), parsed in command-line order each time it
  /// is given (the last wins).
  void option(const std::string& name, ValueParser parse);
  /// An option without a value.
  void flag(const std::string& name, std::function<void()> set);

  /// Parses the tokens after the program name, calling the parsers in order. Returns the first
  /// error ("unknown option 'X'", "--name: missing value" or the option's own), empty on
  /// success. Tokens that are no option of this parser go to `rest` when given (for another
  /// parser), else they are an error.
  [[nodiscard]] std::string parse(std::span<const std::string_view> tokens,
                                  std::vector<std::string_view>* rest = nullptr);
  /// "-h" or "--help" was given.
  [[nodiscard]] bool help() const noexcept { return help_; }

 private:
  std::unique_ptr<CLI::App> app_;
  bool help_ = false;
};

/// "a.b.c.d" or "a.b.c.d:port" into `out` (without a port `out.port` is kept). Empty on
/// success, else an error naming the option.
[[nodiscard]] std::string parseEndpoint(std::string_view name, std::string_view text,
                                        rt::Ipv4Endpoint& out);

/// "a, b or c" of `names`.
[[nodiscard]] std::string oneOf(std::span<const std::string_view> names);

/// One of the names of `choices` into `out` (its value). Empty on success, else "--name: a, b
/// or c, not 'text'".
template <class T, std::size_t N>
[[nodiscard]] std::string parseChoice(std::string_view name, std::string_view text,
                                      const std::array<std::pair<std::string_view, T>, N>& choices,
                                      T& out) {
  std::array<std::string_view, N> names{};
  for (std::size_t i = 0; i < N; ++i) {
    if (choices[i].first == text) {
      out = choices[i].second;
      return {};
    }
    names[i] = choices[i].first;
  }
  return std::string(name) + ": " + oneOf(names) + ", not '" + std::string(text) + "'";
}

/// The one behaviour of every main after its parse: an error -> "program: error" and the usage
/// on stderr, kExitUsage; --help -> the usage on stdout, kExitHelp; otherwise nullopt (go on).
[[nodiscard]] std::optional<int> finish(std::string_view program, const std::string& error,
                                        bool help, const std::string& usage);

/// The tokens after the program name.
[[nodiscard]] std::vector<std::string_view> tokens(int argc, char** argv);

}  // namespace firmware::setup
