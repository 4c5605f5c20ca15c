#include "tendon/experiments/csv.hpp"

#include <iomanip>
#include <sstream>

#include "tendon/experiments/common.hpp"

namespace tendon::experiments {

CsvWriter::CsvWriter(std::ostream& out, int precision) : out_(&out) { *out_ << std::setprecision(precision); }

CsvWriter::CsvWriter(const std::string& path, int precision) : file_(path), out_(&file_) {
  if (!file_) throw Error(path + ": cannot write the CSV file");
  *out_ << std::setprecision(precision);
}

std::vector<std::string> indexed(const std::string& prefix, int n) {
  std::vector<std::string> names;
  for (int i = 0; i < n; ++i) names.push_back(prefix + std::to_string(i));
  return names;
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

}  // namespace tendon::experiments
