#pragma once
// Test helper: the CSV files the closed-loop tests score (the firmware's log, the simulator's
// ground truth), read whole into strings by column name.

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace test_support {

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  [[nodiscard]] std::size_t column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  [[nodiscard]] double number(std::size_t row, std::size_t col) const {
    if (col >= rows[row].size()) return std::numeric_limits<double>::quiet_NaN();
    return std::strtod(rows[row][col].c_str(), nullptr);
  }
  [[nodiscard]] const std::string& text(std::size_t row, std::size_t col) const {
    static const std::string kEmpty;
    return col < rows[row].size() ? rows[row][col] : kEmpty;
  }
};

inline std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream stream(line);
  std::string cell;
  while (std::getline(stream, cell, ',')) out.push_back(cell);
  return out;
}

inline Csv readCsv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) {
    ADD_FAILURE() << "cannot read " << path;
    return csv;
  }
  csv.header = splitCsvLine(line);
  while (std::getline(in, line)) csv.rows.push_back(splitCsvLine(line));
  return csv;
}

}  // namespace test_support
