#pragma once
// The firmware executable's command line (firmware/main.cpp): the FirmwareOptions fields a user
// sets at the cell (addresses, task, mode, planner, real-time policy, log and summary paths).
// Defaults are config/'s. Set-up code: allocates, no exceptions, never prints.

#include <span>
#include <string>
#include <string_view>

#include "firmware/app/firmware.hpp"
#include "firmware/setup/command_line.hpp"
#include "rt/udp_socket.hpp"

namespace firmware::app {

struct FirmwareCommandLine {
  FirmwareOptions firmware;
  std::string json_path;  ///< run summary (writeSummaryJson; "" = none)
  bool help = false;
};

/// Parses the tokens after the program name into `out` (which holds the defaults); "--name
/// value" and "--name=value" both work. The tracking duration is the task path's period unless
/// --duration is given (in any order with --task). Returns an error text naming the option,
/// empty on success; `out` is unchanged on error.
[[nodiscard]] std::string parseFirmwareCommandLine(std::span<const std::string_view> tokens,
                                                   FirmwareCommandLine& out);

/// Usage text, with the defaults.
[[nodiscard]] std::string firmwareCommandLineHelp();

/// "a.b.c.d" or "a.b.c.d:port" (without the port `out.port` is kept). Empty on success.
using setup::parseEndpoint;

using rt::formatEndpoint;

}  // namespace firmware::app
