#include "tendon/experiments/csv.hpp"

#include <iomanip>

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

}  // namespace tendon::experiments
