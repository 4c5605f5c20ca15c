#pragma once
/// \file
/// Shared pieces of the experiments library (host only): loading a map from
/// a preset or a CSV file, and the run-time N to compile-time N dispatch.

#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <tendon/status.hpp>

#include "tendon/experiments/error.hpp"

namespace tendon::experiments {

/// Largest N the program dispatches to (the library itself goes further).
inline constexpr int kMaxJoints = 6;

/// R as read from a file or a preset, before validation.
struct MapSource {
  std::string name;                       // "r2-index" or the file path
  std::vector<std::vector<double>> rows;  // N rows of N+1 radii [m]
  std::vector<int> lines;                 // source line of each row (0 for presets)
  int n() const { return static_cast<int>(rows.size()); }
};

/// Names of the finger presets.
std::vector<std::string> finger_names();

/// Loads R from a CSV file if `csv_file` is not empty, else from the preset
/// `preset` (empty: r2-index), checking the shape (N rows of N+1 numbers,
/// 1 <= N <= kMaxJoints). Throws Error naming the file and line.
MapSource load_map(const std::string& preset, const std::string& csv_file);

/// Calls f(std::integral_constant<int, N>{}) for the run-time n in 1..kMaxJoints.
template <class F>
decltype(auto) with_joints(int n, F&& f) {
  switch (n) {
    case 1: return f(std::integral_constant<int, 1>{});
    case 2: return f(std::integral_constant<int, 2>{});
    case 3: return f(std::integral_constant<int, 3>{});
    case 4: return f(std::integral_constant<int, 4>{});
    case 5: return f(std::integral_constant<int, 5>{});
    case 6: return f(std::integral_constant<int, 6>{});
    default: throw Error("a map must have between 1 and 6 joints");
  }
}

/// R as a fixed-size matrix (the shape has been checked by load_map).
template <int N>
Eigen::Matrix<double, N, N + 1> radii_matrix(const MapSource& src) {
  Eigen::Matrix<double, N, N + 1> r;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N + 1; ++j) r(i, j) = src.rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
  return r;
}

/// Validates the map and returns it, or throws Error naming the file,
/// the line where the fault shows, and what is wrong.
template <class Map>
Map build_map(const MapSource& src, const typename Map::RMatrix& r);

/// Writes a matrix as aligned text rows with a title line.
std::string format_matrix(const std::string& title, const double* data, int rows, int cols, int precision = 5);
template <class Derived>
std::string format_matrix(const std::string& title, const Eigen::MatrixBase<Derived>& m, int precision = 5) {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> copy = m.template cast<double>();
  return format_matrix(title, copy.data(), static_cast<int>(copy.rows()), static_cast<int>(copy.cols()), precision);
}

/// Explains a refused map in words, naming the line where it applies.
std::string describe_map_fault(const MapSource& src, tendon::MapStatus status);

}  // namespace tendon::experiments

#include <tendon/tendon_map.hpp>

namespace tendon::experiments {
template <class Map>
Map build_map(const MapSource& src, const typename Map::RMatrix& r) {
  tendon::MapStatus st = tendon::MapStatus::ok;
  auto map = Map::create(r, &st);
  if (!map) throw Error(describe_map_fault(src, st));
  return *map;
}
}  // namespace tendon::experiments
