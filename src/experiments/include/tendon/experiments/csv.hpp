#pragma once
// The one CSV writer of tendon-sim (host only): every command that writes
// CSV (step, compare, torque-ramp, faults, tda) writes through it, so the
// separators, the number format and the row ends are the same everywhere.

#include <fstream>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tendon::experiments {

/// Writes rows of comma-separated fields, numbers with a fixed number of
/// significant digits (as printf's %.*g), one row per line.
class CsvWriter {
 public:
  /// Writes to `out`, which must outlive the writer.
  CsvWriter(std::ostream& out, int precision);
  /// Writes to the file `path`; Error ("<path>: cannot write the CSV
  /// file") if it cannot be opened.
  CsvWriter(const std::string& path, int precision);

  /// Writes one row. Each argument is one field (a number, a string), one
  /// field per coefficient (an Eigen vector) or one per element (a vector
  /// of column names).
  template <class... Fields>
  void row(const Fields&... fields) {
    first_ = true;
    (put(fields), ...);
    *out_ << '\n';
  }

  void flush() { out_->flush(); }

 private:
  void separate() {
    if (!first_) *out_ << ',';
    first_ = false;
  }
  void put(double v) {
    separate();
    *out_ << v;
  }
  void put(int v) {
    separate();
    *out_ << v;
  }
  void put(const char* s) {
    separate();
    *out_ << s;
  }
  void put(const std::string& s) { put(s.c_str()); }
  void put(const std::vector<std::string>& names) {
    for (const std::string& n : names) put(n);
  }
  template <class Derived>
  void put(const Eigen::DenseBase<Derived>& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i) put(static_cast<double>(v(i)));
  }

  std::ofstream file_;
  std::ostream* out_;
  bool first_ = true;
};

/// The column names prefix0, prefix1, ..., prefix{n-1}.
std::vector<std::string> indexed(const std::string& prefix, int n);

/// The fields of one CSV line, each with its surrounding blanks removed (a
/// trailing comma gives an empty last field); for the readers of logs and
/// plans (identify.hpp).
std::vector<std::string> split_csv_line(const std::string& line);

}  // namespace tendon::experiments
