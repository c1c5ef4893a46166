#pragma once
// The one error of set-up code (the Firmware and Simulator constructors, their sockets, files
// and models): which component, what was wrong, the value, and its kind, so that a main, the
// demo or a test can tell a bad configuration from a robot that cannot be reached or a failed
// file or socket. A std::runtime_error, so code that catches those goes on working. Run-time
// faults are statuses, never this.

#include <cstdint>
#include <stdexcept>
#include <string>

namespace firmware::setup {

enum class SetupFault : std::uint8_t {
  kConfiguration,  ///< a setting, the model or the task cannot work as given
  kUnreachable,    ///< the robot (or sensor) does not answer
  kIo,             ///< a socket, file or thread could not be had
};

[[nodiscard]] constexpr const char* toString(SetupFault kind) noexcept {
  switch (kind) {
    case SetupFault::kConfiguration:
      return "bad configuration";
    case SetupFault::kUnreachable:
      return "unreachable";
    case SetupFault::kIo:
      return "I/O error";
  }
  return "?";
}

/// Exit statuses of the firmware (and the tools that map set-up errors): kIo is the ordinary
/// error status 1.
inline constexpr int kExitError = 1;
inline constexpr int kExitConfiguration = 4;
inline constexpr int kExitUnreachable = 5;

[[nodiscard]] constexpr int exitStatus(SetupFault kind) noexcept {
  switch (kind) {
    case SetupFault::kConfiguration:
      return kExitConfiguration;
    case SetupFault::kUnreachable:
      return kExitUnreachable;
    case SetupFault::kIo:
      return kExitError;
  }
  return kExitError;
}

class SetupError : public std::runtime_error {
 public:
  /// what(): "component: problem" and " ('value')" when a value is given.
  SetupError(SetupFault kind, std::string component, std::string problem, std::string value = {})
      : std::runtime_error(component + ": " + problem +
                           (value.empty() ? std::string() : " ('" + value + "')")),
        kind_(kind),
        component_(std::move(component)),
        problem_(std::move(problem)),
        value_(std::move(value)) {}

  [[nodiscard]] SetupFault kind() const noexcept { return kind_; }
  [[nodiscard]] const std::string& component() const noexcept { return component_; }
  [[nodiscard]] const std::string& problem() const noexcept { return problem_; }
  [[nodiscard]] const std::string& value() const noexcept { return value_; }

 private:
  SetupFault kind_;
  std::string component_;
  std::string problem_;
  std::string value_;
};

}  // namespace firmware::setup
