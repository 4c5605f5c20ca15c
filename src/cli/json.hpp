#pragma once
// The JSON output of tendon-sim (--json, compare.json), made from the typed
// reports at the edge of the program.

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "tendon/experiments/experiments.hpp"
#include "tendon/experiments/faults.hpp"
#include "tendon/experiments/pil.hpp"

namespace tendon_cli {
using namespace tendon::experiments;  // NOLINT(google-build-using-namespace): the program's private header

/// Row-major nested JSON array of a matrix (a vector becomes a flat array).
template <class Derived>
nlohmann::json to_json(const Eigen::MatrixBase<Derived>& m) {
  nlohmann::json a = nlohmann::json::array();
  if (m.cols() == 1 || m.rows() == 1) {
    for (Eigen::Index i = 0; i < m.size(); ++i) a.push_back(m(i));
    return a;
  }
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    a.push_back(row);
  }
  return a;
}

nlohmann::json to_json(const StepReport& r);
/// The step's report, and a pose-dependent finger's arms as its file has them (model.R_polynomial).
nlohmann::json to_json(const StepRun& run);
nlohmann::json to_json(const RampReport& r);
nlohmann::json to_json(const FaultResult& r);
nlohmann::json to_json(const FaultSettings& s);
nlohmann::json to_json(const PilResult& r);

}  // namespace tendon_cli
