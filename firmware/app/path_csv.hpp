#pragma once
// The customer's own task path from a CSV file (`firmware --task FILE.csv`): rows "t,x,y" of
// time [s] from 0 and the contact point's position [m] in the surface plane, along e1 (the
// configured path axis projected on the plane) and e2 = n x e1, from the configured contact
// point (config::contact::kPoint). The path runs periodically: its last row must come back to
// its first (within config::task::kTablePathClosure). Lines that are empty or start with '#'
// are skipped, and a first line that is not numbers is taken as a header. Set-up only (file
// I/O, heap); the loop samples the spline built from it.

#include <string>

#include "planner/reference/path.hpp"

namespace firmware::app {

/// Reads `file` into `out`. Empty on success, else what is wrong (with the row number).
[[nodiscard]] std::string loadPathCsv(const std::string& file, planner::reference::Path& out);

}  // namespace firmware::app
