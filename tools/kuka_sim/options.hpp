#pragma once
// kuka_sim's command line: every SimulatorOptions field, the fault options of faults.hpp and the
// run summary path. Defaults are config/'s. Set-up code: allocates.

#include <span>
#include <string>
#include <string_view>

#include "firmware/setup/command_line.hpp"
#include "rt/udp_socket.hpp"
#include "tools/kuka_sim/simulator.hpp"

namespace kuka_sim {

struct CommandLine {
  SimulatorOptions simulator;
  std::string json_path;  ///< run summary ("" = none)
  bool help = false;
  bool quiet = false;  ///< no progress lines (the ready line is always printed)
};

/// Parses the tokens after the program name into `out` (which holds the defaults). Returns an
/// error text naming the option, empty on success.
[[nodiscard]] std::string parseCommandLine(std::span<const std::string_view> tokens,
                                           CommandLine& out);

/// Usage text, with the defaults.
[[nodiscard]] std::string commandLineHelp();

/// "a.b.c.d:port" (port optional: keeps `out.port`). Empty on success.
using firmware::setup::parseEndpoint;
using rt::formatEndpoint;

}  // namespace kuka_sim
