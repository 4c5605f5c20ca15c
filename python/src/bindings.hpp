#pragma once
// What the Python module's translation units share: the map of any N behind
// one interface, the dispatch on N, and each unit's binding function.
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <tendon/tendon.hpp>

#include "tendon/experiments/common.hpp"

namespace tendon_python {

namespace py = pybind11;

// Calls fn(std::integral_constant<int, N>) for the n given (1..6), as the
// experiments library dispatches; ValueError for another n.
template <class Fn>
auto dispatch(int n, Fn&& fn) {
  namespace tx = tendon::experiments;
  if (n < 1 || n > tx::kMaxJoints)
    throw py::value_error("a finger has 1 to " + std::to_string(tx::kMaxJoints) + " joints, got " + std::to_string(n));
  return tx::with_joints(n, std::forward<Fn>(fn));
}

// The map of any N behind one interface.
class AnyMap {
 public:
  virtual ~AnyMap() = default;
  virtual int n() const = 0;
  virtual Eigen::MatrixXd R() const = 0;
  virtual Eigen::VectorXd W() const = 0;
  virtual Eigen::MatrixXd P() const = 0;
  virtual Eigen::MatrixXd P_inv() const = 0;
  virtual Eigen::MatrixXd R_pinv() const = 0;
  virtual double w_ratio() const = 0;
};

template <int N>
class MapN final : public AnyMap {
 public:
  explicit MapN(tendon::TendonMap<N, double> m) : map(std::move(m)) {}
  int n() const override { return N; }
  Eigen::MatrixXd R() const override { return map.R(); }
  Eigen::VectorXd W() const override { return map.W().transpose(); }
  Eigen::MatrixXd P() const override { return map.P(); }
  Eigen::MatrixXd P_inv() const override { return map.P_inverse(); }
  Eigen::MatrixXd R_pinv() const override { return map.pseudo_inverse(); }
  double w_ratio() const override { return map.w_ratio(); }
  tendon::TendonMap<N, double> map;
};

// The fixed-size map behind `map` (map.n() == N).
template <int N>
const tendon::TendonMap<N, double>& map_of(const AnyMap& map) {
  return static_cast<const MapN<N>&>(map).map;
}

// tendon._tendon's controllers, simulated finger and gain design (control.cpp).
void bind_control(py::module_& m);

}  // namespace tendon_python
