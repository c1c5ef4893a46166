#include "firmware/app/path_csv.hpp"

#include <charconv>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <vector>

#include "config/config.hpp"

namespace firmware::app {

namespace model = planner::model;

namespace {

/// The numbers of one comma-separated line (false if a cell is not a whole number).
bool parseRow(std::string_view line, std::vector<double>& cells) {
  cells.clear();
  for (;;) {
    const std::size_t comma = line.find(',');
    std::string_view cell = line.substr(0, comma);
    while (!cell.empty() && (cell.front() == ' ' || cell.front() == '\t')) cell.remove_prefix(1);
    while (!cell.empty() && (cell.back() == ' ' || cell.back() == '\t' || cell.back() == '\r')) {
      cell.remove_suffix(1);
    }
    double v = 0.0;
    const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
    if (cell.empty() || ec != std::errc{} || end != cell.data() + cell.size()) return false;
    cells.push_back(v);
    if (comma == std::string_view::npos) return true;
    line.remove_prefix(comma + 1);
  }
}

}  // namespace

std::string loadPathCsv(const std::string& file, planner::reference::Path& out) {
  std::ifstream in(file);
  if (!in) return "--task: cannot read '" + file + "'";
  std::vector<double> t, x, y, cells;
  std::string line;
  bool first = true;
  for (std::size_t row = 1; std::getline(in, line); ++row) {
    if (line.empty() || line[0] == '#' || line == "\r") continue;
    const bool numbers = parseRow(line, cells);
    if (first && !numbers) {  // a header
      first = false;
      continue;
    }
    first = false;
    if (!numbers || cells.size() != 3) {
      return "--task: " + file + " row " + std::to_string(row) + ": expected t,x,y numbers";
    }
    t.push_back(cells[0]);
    x.push_back(cells[1]);
    y.push_back(cells[2]);
  }
  try {
    auto curve = std::make_shared<const planner::reference::PeriodicSpline2>(
        std::move(t), std::move(x), std::move(y), config::task::kTablePathClosure);
    out = planner::reference::Path::fromTable(
        model::toEigen(config::contact::kPoint), model::toEigen(config::contact::kNormal),
        model::toEigen(config::task::kPathAxis), std::move(curve));
  } catch (const std::invalid_argument& e) {
    return "--task: " + file + ": " + e.what();
  }
  return {};
}

}  // namespace firmware::app
