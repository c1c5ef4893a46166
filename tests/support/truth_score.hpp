#pragma once
// Test helper: a closed-loop run scored on the simulator's ground truth, as the demo scores it
// (tools/scripts/score_run.py). Each firmware log row of the tracking phase (state == track) is
// joined to the truth row nearest in robot time t (within kMaxSkew); the path error is the
// in-plane distance (perpendicular to the pad's normal) of the true contact point
// (contact_x/y/z) from the firmware's reference point of that cycle (tip_ref_x/y/z), the force
// error the true normal force minus the firmware's desired force of that cycle. Not the
// firmware's own forward kinematics: a wrong model of the arm or the tool would fool those.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "tests/support/csv.hpp"

namespace test_support {

/// The ground truth over the tracking phase (or a window of it).
struct TruthScore {
  std::size_t rows = 0;            ///< tracking log rows joined to a truth row
  std::size_t unmatched = 0;       ///< tracking log rows without a truth row within kMaxSkew
  std::size_t out_of_contact = 0;  ///< joined rows whose truth is out of contact
  double rmse_path = 0.0;          ///< [m] in-plane |true contact point - tip_ref|
  double max_path_error = 0.0;     ///< [m]
  double rmse_force = 0.0;         ///< [N] true F_n - the firmware's desired force
  double max_force = 0.0;          ///< [N] true F_n over the whole truth log (all phases)
};

/// [s] the largest time difference of joined rows (score_run.py's --max-skew): half a period.
inline constexpr double kMaxSkew = 0.5e-3;

/// The truth score of the log rows in state track with t in [from, to] (default: all of them);
/// `normal` is the pad's unit normal (the in-plane projection's).
inline TruthScore scoreTruth(const Csv& log, const Csv& truth,
                             const std::array<double, 3>& normal = {0.0, 0.0, 1.0},
                             double from = -std::numeric_limits<double>::infinity(),
                             double to = std::numeric_limits<double>::infinity()) {
  TruthScore score;
  if (log.rows.empty() || truth.rows.empty()) {
    ADD_FAILURE() << "an empty log (" << log.rows.size() << " rows) or truth (" << truth.rows.size()
                  << " rows)";
    return score;
  }
  const std::size_t tt = truth.column("t"), f = truth.column("normal_force");
  const std::size_t contact = truth.column("in_contact");
  const std::size_t cp[3] = {truth.column("contact_x"), truth.column("contact_y"),
                             truth.column("contact_z")};
  for (std::size_t i = 0; i < truth.rows.size(); ++i) {
    score.max_force = std::max(score.max_force, truth.number(i, f));
  }
  const std::size_t t = log.column("t"), state = log.column("state");
  const std::size_t desired = log.column("force_desired");
  const std::size_t ref[3] = {log.column("tip_ref_x"), log.column("tip_ref_y"),
                              log.column("tip_ref_z")};
  double sum2_path = 0.0, sum2_force = 0.0;
  std::size_t j = 0;  // the truth row nearest the last joined time (both logs in time order)
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    if (log.text(i, state) != "track") continue;
    const double time = log.number(i, t);
    if (time < from || time > to) continue;
    while (j + 1 < truth.rows.size() &&
           std::abs(truth.number(j + 1, tt) - time) <= std::abs(truth.number(j, tt) - time)) {
      ++j;
    }
    if (std::abs(truth.number(j, tt) - time) > kMaxSkew) {
      ++score.unmatched;
      continue;
    }
    ++score.rows;
    if (truth.text(j, contact) == "0") ++score.out_of_contact;
    std::array<double, 3> d{};
    double along = 0.0;
    for (int a = 0; a < 3; ++a) {
      d[a] = truth.number(j, cp[a]) - log.number(i, ref[a]);
      along += d[a] * normal[a];
    }
    double e2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double in_plane = d[a] - along * normal[a];
      e2 += in_plane * in_plane;
    }
    sum2_path += e2;
    score.max_path_error = std::max(score.max_path_error, std::sqrt(e2));
    const double e = truth.number(j, f) - log.number(i, desired);
    sum2_force += e * e;
  }
  if (score.rows > 0) {
    score.rmse_path = std::sqrt(sum2_path / static_cast<double>(score.rows));
    score.rmse_force = std::sqrt(sum2_force / static_cast<double>(score.rows));
  }
  return score;
}

}  // namespace test_support
