#include "tools/sysid/log_samples.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "config/tools/sysid.hpp"

namespace sysid {

namespace {

using V3 = std::array<double, 3>;

double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// |a - (a . n) n|: the part of a in the surface plane.
double tangential(const V3& a, const V3& n) {
  const double an = dot(a, n);
  const V3 t{a[0] - an * n[0], a[1] - an * n[1], a[2] - an * n[2]};
  return std::sqrt(dot(t, t));
}

bool inContactState(const std::string& s) {
  return s == "descend" || s == "settle" || s == "track";
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream stream(line);
  std::string cell;
  while (std::getline(stream, cell, ',')) out.push_back(cell);
  return out;
}

}  // namespace

std::string readFirmwareLog(const std::string& path, LogColumns& out) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return "cannot read " + path;
  const std::vector<std::string> header = split(line);
  const auto column = [&](const char* name) -> int {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<int>(i);
    }
    return -1;
  };
  const char* names[] = {"t",     "state", "force_x", "force_y",   "force_z",   "normal_force",
                         "tip_x", "tip_y", "tip_z",   "tip_ref_x", "tip_ref_y", "tip_ref_z"};
  std::array<int, 12> col{};
  for (std::size_t i = 0; i < col.size(); ++i) {
    col[i] = column(names[i]);
    if (col[i] < 0) return path + ": no column " + names[i] + " (not a firmware log?)";
  }
  LogColumns log;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    const std::vector<std::string> cells = split(line);
    double v[12] = {};
    for (std::size_t i = 0; i < col.size(); ++i) {
      const auto c = static_cast<std::size_t>(col[i]);
      if (c >= cells.size()) return path + ": row " + std::to_string(row) + " is short";
      if (i == 1) continue;
      char* end = nullptr;
      v[i] = std::strtod(cells[c].c_str(), &end);
      if (end == cells[c].c_str() || !std::isfinite(v[i])) {
        return path + ": row " + std::to_string(row) + ", " + names[i] + " is not a number";
      }
    }
    log.t.push_back(v[0]);
    log.state.push_back(cells[static_cast<std::size_t>(col[1])]);
    log.force.push_back({v[2], v[3], v[4]});
    log.normal_force.push_back(v[5]);
    log.tip.push_back({v[6], v[7], v[8]});
    log.tip_ref.push_back({v[9], v[10], v[11]});
  }
  out = std::move(log);
  return {};
}

std::vector<IndentationSample> indentationSamples(const LogColumns& log, const V3& n) {
  std::vector<IndentationSample> out;
  std::size_t first = log.t.size();
  for (std::size_t i = 0; i < log.t.size(); ++i) {
    if (inContactState(log.state[i]) && log.normal_force[i] >= config::sysid::kContactForce) {
      first = i;
      break;
    }
  }
  if (first == log.t.size()) return out;
  const V3& p0 = log.tip[first];
  for (std::size_t i = first; i < log.t.size(); ++i) {
    if (!inContactState(log.state[i])) break;  // retracting (or a fault): the probe is over
    const V3 d{p0[0] - log.tip[i][0], p0[1] - log.tip[i][1], p0[2] - log.tip[i][2]};
    out.push_back({dot(d, n), log.normal_force[i]});
  }
  return out;
}

std::vector<SlidingSample> slidingSamples(const LogColumns& log, const V3& n) {
  std::vector<SlidingSample> out;
  const std::size_t rows = log.t.size();
  if (log.state.size() != rows || log.force.size() != rows || log.tip.size() != rows ||
      log.tip_ref.size() != rows) {
    return out;  // not one log's columns
  }
  const auto w = static_cast<std::size_t>(config::sysid::kSpeedWindow);
  double travel = 0.0;  // [m] since the last reversal or stop
  V3 last_v{};
  double last_t = rows > w ? log.t[w] : 0.0;  // the first row that can be a sample
  // The in-plane velocity of a column of points by a central difference over +-w rows.
  const auto velocity = [&](const std::vector<V3>& p, std::size_t i, double dt) {
    V3 v{(p[i + w][0] - p[i - w][0]) / dt, (p[i + w][1] - p[i - w][1]) / dt,
         (p[i + w][2] - p[i - w][2]) / dt};
    const double vn = dot(v, n);
    for (std::size_t k = 0; k < 3; ++k) v[k] -= vn * n[k];
    return v;
  };
  for (std::size_t i = w; i + w < log.t.size(); ++i) {
    if (log.state[i - w] != "track" || log.state[i] != "track" || log.state[i + w] != "track") {
      travel = 0.0;  // the travel counts from the first tracking row on
      last_t = log.t[i];
      continue;
    }
    const double dt = log.t[i + w] - log.t[i - w];
    if (!(dt > 0.0)) continue;
    const V3 v = velocity(log.tip, i, dt);
    const double speed = std::sqrt(dot(v, v));
    // A stop or a turn by more than 90 degrees starts the pre-sliding again.
    if (speed < config::sysid::kMinSlidingSpeed || dot(v, last_v) < 0.0) {
      travel = 0.0;
    } else {
      travel += speed * (log.t[i] - last_t);
    }
    last_v = v;
    last_t = log.t[i];
    if (travel < config::sysid::kPreslidingTravel) continue;
    // Steady sliding only: where the tip runs ahead of or behind its reference, the contact has
    // just slipped from a stick (or is sticking), and its friction is not the sliding law's.
    const V3 v_ref = velocity(log.tip_ref, i, dt);
    const double speed_ref = std::sqrt(dot(v_ref, v_ref));
    if (std::abs(speed - speed_ref) > config::sysid::kSteadySlidingTolerance * speed_ref) continue;
    out.push_back({dot(log.force[i], n), speed, tangential(log.force[i], n)});
  }
  return out;
}

}  // namespace sysid
