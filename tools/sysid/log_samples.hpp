#pragma once
// Identification samples from the firmware's per-cycle log (firmware --log, the `probe` and
// `slide` tasks), from a simulated run or from the real robot alike.
//
// Indentation: contact is detected at the first row of the run whose normal force reaches
// config::sysid::kContactForce (during the descent); the depth of every later in-contact row
// (descend, settle, track) is how far the contact point has moved below that row's along the
// surface normal. The fit then finds the true first-contact height as its offset (the detector
// fires only once the tip is already a little way in).
// Sliding: the tracking rows, with the contact point's tangential speed from a central
// difference over config::sysid::kSpeedWindow rows, and the friction as the tangential part of
// the measured contact force; rows within config::sysid::kPreslidingTravel of travel after a
// stop or a reversal are left out (the contact still sticks there while the pad shears), and so
// are rows whose speed is off its reference's (the path's) by more than
// config::sysid::kSteadySlidingTolerance: a stick just released, or a contact sticking.

#include <array>
#include <string>
#include <vector>

#include "tools/sysid/fit.hpp"

namespace sysid {

/// The columns of a firmware log that the fits use, one entry per row.
struct LogColumns {
  std::vector<double> t;                       ///< [s] robot time
  std::vector<std::string> state;              ///< supervisor state name
  std::vector<std::array<double, 3>> force;    ///< [N] filtered contact force on the tool (world)
  std::vector<double> normal_force;            ///< [N]
  std::vector<std::array<double, 3>> tip;      ///< [m] contact point (world)
  std::vector<std::array<double, 3>> tip_ref;  ///< [m] its reference (the task's path)
};

/// Reads a firmware log CSV; empty string on success, else what is wrong (file, column, row).
[[nodiscard]] std::string readFirmwareLog(const std::string& path, LogColumns& out);

/// Indentation samples after the first contact, along the unit surface normal n.
[[nodiscard]] std::vector<IndentationSample> indentationSamples(const LogColumns& log,
                                                                const std::array<double, 3>& n);

/// Sliding samples of the tracking rows.
[[nodiscard]] std::vector<SlidingSample> slidingSamples(const LogColumns& log,
                                                        const std::array<double, 3>& n);

}  // namespace sysid
