#pragma once
// SIGINT and SIGTERM as a stop request, for the mains of the firmware and the tools: one handler
// that raises a flag and counts. No SA_RESTART: a signal cuts a blocking wait (a socket, a
// sleep) short, so a loop sees the stop within one wait. Set-up code (installStopSignals), then
// wait-free reads.

#include <atomic>

namespace rt {

/// Installs the handler for SIGINT and SIGTERM (process-wide, replaces any earlier one).
void installStopSignals() noexcept;

/// Raised by the first SIGINT or SIGTERM.
[[nodiscard]] const std::atomic<bool>& stopRequested() noexcept;

/// How many SIGINT and SIGTERM have arrived since installStopSignals().
[[nodiscard]] int stopSignalCount() noexcept;

}  // namespace rt
