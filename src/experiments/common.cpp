#include "tendon/experiments/common.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <Eigen/LU>
#include <tendon/presets.hpp>

namespace tendon::experiments {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::string where(const MapSource& src, int line) {
  if (line <= 0) return src.name;
  return src.name + ":" + std::to_string(line);
}

MapSource preset(const std::string& name) {
  MapSource src;
  src.name = name;
  if (name == "r2-index") {
    const auto r = tendon::presets::r2_index_radii<double>();
    for (int i = 0; i < 3; ++i) {
      std::vector<double> row;
      for (int j = 0; j < 4; ++j) row.push_back(r(i, j));
      src.rows.push_back(row);
      src.lines.push_back(0);
    }
    return src;
  }
  throw Error("unknown finger '" + name + "' (known: r2-index)");
}

MapSource read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open the map file");
  MapSource src;
  src.name = path;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    line = trim(line);
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    int col = 0;
    while (std::getline(ss, cell, ',')) {
      ++col;
      const std::string c = trim(cell);
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      if (c.empty() || end == nullptr || *end != '\0')
        throw Error(path + ":" + std::to_string(lineno) + ": column " + std::to_string(col) + " is not a number: '" +
                    c + "'");
      if (!std::isfinite(v))
        throw Error(path + ":" + std::to_string(lineno) + ": column " + std::to_string(col) + " is not finite: '" + c +
                    "'");
      row.push_back(v);
    }
    if (!line.empty() && line.back() == ',') throw Error(path + ":" + std::to_string(lineno) + ": empty last column");
    if (!src.rows.empty() && row.size() != src.rows.front().size())
      throw Error(path + ":" + std::to_string(lineno) + ": ragged row: " + std::to_string(row.size()) +
                  " values, the first row has " + std::to_string(src.rows.front().size()));
    src.rows.push_back(row);
    src.lines.push_back(lineno);
  }
  if (src.rows.empty()) throw Error(path + ": the map file holds no rows (expected N rows of N+1 radii in metres)");
  const int n = src.n();
  const int m = static_cast<int>(src.rows.front().size());
  if (m != n + 1)
    throw Error(path + ":" + std::to_string(src.lines.back()) + ": " + std::to_string(n) + " rows of " +
                std::to_string(m) + " values; an n+1 map needs N rows of N+1 radii");
  if (n > kMaxJoints)
    throw Error(path + ":" + std::to_string(src.lines.back()) + ": " + std::to_string(n) +
                " joints; tendon-sim handles 1 to " + std::to_string(kMaxJoints));
  return src;
}

}  // namespace

std::vector<std::string> finger_names() { return {"r2-index"}; }

MapSource load_map(const std::string& preset_name, const std::string& csv_file) {
  if (!csv_file.empty()) return read_csv(csv_file);
  return preset(preset_name.empty() ? "r2-index" : preset_name);
}

std::string describe_map_fault(const MapSource& src, tendon::MapStatus status) {
  const int n = src.n();
  const int m = n + 1;
  Eigen::MatrixXd r(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) r(i, j) = src.rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
  const int first = src.lines.empty() ? 0 : src.lines.front();
  const int last = src.lines.empty() ? 0 : src.lines.back();
  switch (status) {
    case tendon::MapStatus::rank_deficient: {
      // Name the first row that adds nothing to the rows above it.
      for (int i = 0; i < n; ++i) {
        Eigen::FullPivLU<Eigen::MatrixXd> lu(r.topRows(i + 1));
        lu.setThreshold(1e-10);
        if (lu.rank() < i + 1)
          return where(src, src.lines[static_cast<std::size_t>(i)]) + ": R is not full row rank: row " +
                 std::to_string(i + 1) + " is zero or a combination of the rows above it";
      }
      return where(src, first) + ": R is too ill-conditioned to be treated as full row rank";
    }
    case tendon::MapStatus::not_tendon_controllable: {
      Eigen::FullPivLU<Eigen::MatrixXd> lu(r);
      const Eigen::VectorXd w = lu.kernel().col(0);
      std::ostringstream os;
      os << where(src, first);
      if (last != first) os << "-" << last;
      os << ": not tendon-controllable: the null space of R (" << w.normalized().transpose()
         << ") has no all-positive vector, so some torque needs a pushing tendon";
      return os.str();
    }
    case tendon::MapStatus::not_finite: return where(src, first) + ": R holds a value that is not finite";
    case tendon::MapStatus::out_of_range: {
      std::ostringstream os;
      os << where(src, first);
      if (last != first) os << "-" << last;
      const double r_max = r.cwiseAbs().maxCoeff();
      os << ": radii out of range: the largest |radius| is " << r_max << " m, so R R^T "
         << (r_max > 1.0 ? "overflows" : "underflows") << " (radii are in metres)";
      return os.str();
    }
    case tendon::MapStatus::ok: break;
  }
  return where(src, first) + ": map refused (" + tendon::to_string(status) + ")";
}

std::string format_matrix(const std::string& title, const double* data, int rows, int cols, int precision) {
  std::string out = title + "\n";
  char buf[64];
  for (int i = 0; i < rows; ++i) {
    out += "  ";
    for (int j = 0; j < cols; ++j) {
      std::snprintf(buf, sizeof buf, " %*.*f", precision + 6, precision, data[i * cols + j]);
      out += buf;
    }
    out += "\n";
  }
  return out;
}

}  // namespace tendon::experiments
