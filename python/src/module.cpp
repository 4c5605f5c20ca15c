// The Python package's native part, tendon._tendon: the map and the tension
// distribution for 1 to 6 joints (the fixed-size classes chosen by R's
// shape at run time), batches solved in C++ without the GIL, finger files,
// and the step experiment; control.cpp binds the rest. The Python side
// (tendon/__init__.py) re-exports it.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <tendon/tendon.hpp>

#include "bindings.hpp"
#include "tendon/experiments/common.hpp"
#include "tendon/experiments/experiments.hpp"
#include "tendon/experiments/finger_file.hpp"

namespace py = pybind11;
namespace tx = tendon::experiments;

using namespace tendon_python;  // NOLINT: this file binds that namespace's types

namespace {

std::shared_ptr<AnyMap> make_map(const py::object& given) {
  using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
  const Array a = Array::ensure(given);  // empty for text, a ragged list, an object that is no array
  if (!a || a.ndim() != 2)
    throw py::value_error("R: expected an array of numbers of shape (n, n + 1) [m], got " +
                          std::string(py::str(py::repr(given))).substr(0, 80));
  const Eigen::MatrixXd r = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      a.data(), a.shape(0), a.shape(1));
  if (r.cols() != r.rows() + 1)
    throw py::value_error("R: expected shape (n, n + 1), got (" + std::to_string(r.rows()) + ", " +
                          std::to_string(r.cols()) + ")");
  return dispatch(static_cast<int>(r.rows()), [&](auto k) -> std::shared_ptr<AnyMap> {
    constexpr int N = decltype(k)::value;
    tendon::MapStatus status = tendon::MapStatus::ok;
    auto m = tendon::TendonMap<N, double>::create(Eigen::Matrix<double, N, N + 1>(r), &status);
    if (!m) throw py::value_error(std::string("R refused: ") + tendon::to_string(status));
    return std::make_shared<MapN<N>>(*m);
  });
}

// The tension distribution of any N: one torque, or a batch on threads.
class AnyTda {
 public:
  virtual ~AnyTda() = default;
  virtual int n() const = 0;
  // tau: (M, n) row-major; f: (M, n + 1); alpha, status: (M,).
  virtual void solve(const double* tau, std::int64_t rows, double* f, double* alpha, int* status,
                     int threads) const = 0;
  // One torque (n values) into f (n + 1 values), without threads.
  virtual tendon::SolveStatus solve_one(const double* tau, double* f, double& alpha) const = 0;
};

template <int N>
class TdaN final : public AnyTda {
 public:
  explicit TdaN(tendon::TensionDistribution<N, double> t) : tda_(std::move(t)) {}
  int n() const override { return N; }
  tendon::SolveStatus solve_one(const double* tau, double* f, double& alpha) const override {
    typename tendon::TensionDistribution<N, double>::Result out;
    const tendon::SolveStatus s = tda_.solve(Eigen::Map<const Eigen::Matrix<double, N, 1>>(tau), out);
    for (int i = 0; i < N + 1; ++i) f[i] = out.f(i);
    alpha = out.alpha;
    return s;
  }
  void solve(const double* tau, std::int64_t rows, double* f, double* alpha, int* status, int threads) const override {
    auto range = [&](std::int64_t from, std::int64_t to) {
      typename tendon::TensionDistribution<N, double>::Result out;
      for (std::int64_t k = from; k < to; ++k) {
        const Eigen::Map<const Eigen::Matrix<double, N, 1>> t(tau + k * N);
        status[k] = static_cast<int>(tda_.solve(t, out));
        alpha[k] = out.alpha;
        for (int i = 0; i < N + 1; ++i) f[k * (N + 1) + i] = out.f(i);
      }
    };
    const int workers = static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(threads, rows)));
    if (workers == 1) return range(0, rows);
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(range, rows * w / workers, rows * (w + 1) / workers);
    for (std::thread& t : pool) t.join();
  }

 private:
  tendon::TensionDistribution<N, double> tda_;
};

std::shared_ptr<AnyTda> make_tda(const AnyMap& map, double f_min, double f_max, const std::string& algorithm,
                                 int max_iterations) {
  tendon::TdaSettings s;
  if (algorithm == "paper")
    s.algorithm = tendon::Algorithm::paper;
  else if (algorithm == "simplex")
    s.algorithm = tendon::Algorithm::simplex;
  else if (algorithm != "exact")
    throw py::value_error("algorithm: expected 'exact', 'paper' or 'simplex', got '" + algorithm + "'");
  s.max_iterations = max_iterations;
  return dispatch(map.n(), [&](auto k) -> std::shared_ptr<AnyTda> {
    constexpr int N = decltype(k)::value;
    const auto& m = map_of<N>(map);
    tendon::LimitsStatus status = tendon::LimitsStatus::ok;
    auto t = tendon::TensionDistribution<N, double>::create(m, {f_min, f_max}, s, &status);
    if (!t) throw py::value_error(std::string("limits refused: ") + tendon::to_string(status));
    return std::make_shared<TdaN<N>>(*t);
  });
}

// rows[k].*member (a vector of `cols` values each) as a (rows, cols) array.
template <class Row>
py::array_t<double> columns(const std::vector<Row>& rows, Eigen::VectorXd Row::*member, py::ssize_t cols) {
  py::array_t<double> a({static_cast<py::ssize_t>(rows.size()), cols});
  auto v = a.mutable_unchecked<2>();
  for (std::size_t k = 0; k < rows.size(); ++k)
    for (py::ssize_t j = 0; j < cols; ++j) v(static_cast<py::ssize_t>(k), j) = (rows[k].*member)(j);
  return a;
}

py::dict step_run(const tx::StepRun& run) {
  const std::size_t rows = run.rows.size();
  const auto n = static_cast<py::ssize_t>(run.settings.target.size());
  py::array_t<double> t(static_cast<py::ssize_t>(rows)), alpha(static_cast<py::ssize_t>(rows));
  py::array_t<double> q({static_cast<py::ssize_t>(rows), n}), qref({static_cast<py::ssize_t>(rows), n});
  py::array_t<double> f({static_cast<py::ssize_t>(rows), n + 1}), u({static_cast<py::ssize_t>(rows), n + 1});
  auto tt = t.mutable_unchecked<1>();
  auto aa = alpha.mutable_unchecked<1>();
  auto qq = q.mutable_unchecked<2>();
  auto rr = qref.mutable_unchecked<2>();
  auto ff = f.mutable_unchecked<2>();
  auto uu = u.mutable_unchecked<2>();
  for (std::size_t k = 0; k < rows; ++k) {
    const tx::StepRow& r = run.rows[k];
    const auto i = static_cast<py::ssize_t>(k);
    tt(i) = r.t;
    aa(i) = r.alpha;
    for (py::ssize_t j = 0; j < n; ++j) {
      qq(i, j) = r.q(j);
      rr(i, j) = r.q_ref(j);
    }
    for (py::ssize_t j = 0; j < n + 1; ++j) {
      ff(i, j) = r.f(j);
      uu(i, j) = r.u(j);
    }
  }
  py::dict report;
  report["finger"] = run.report.finger;
  report["joints"] = run.report.joints;
  report["rate_hz"] = run.report.rate_hz;
  report["duration"] = run.report.duration;
  py::list segments;
  for (const tx::StepSegmentReport& sg : run.report.segments) {
    py::list joints;
    for (const tx::JointStepReport& j : sg.joints) {
      py::dict d;
      d["settling_time"] = j.settling_time;
      d["analytic_settling_time"] = j.analytic_settling_time;
      d["overshoot_deg"] = j.overshoot_deg;
      d["wrong_way_deg"] = j.wrong_way_deg;
      joints.append(d);
    }
    py::dict s;
    s["joints"] = joints;
    s["tension_min"] = sg.tension_min;
    s["tension_max"] = sg.tension_max;
    segments.append(s);
  }
  report["segments"] = segments;
  py::dict out;
  out["t"] = t;
  out["q"] = q;
  out["qref"] = qref;
  out["f"] = f;
  out["u"] = u;
  out["x"] = columns(run.rows, &tx::StepRow::x, n + 1);
  out["alpha"] = alpha;
  out["report"] = report;
  return out;
}

py::dict ramp_run(const tx::RampRun& run) {
  const auto n = static_cast<py::ssize_t>(run.report.joints.size());
  py::array_t<double> t(static_cast<py::ssize_t>(run.rows.size())), alpha(static_cast<py::ssize_t>(run.rows.size()));
  for (std::size_t k = 0; k < run.rows.size(); ++k) {
    t.mutable_at(static_cast<py::ssize_t>(k)) = run.rows[k].t;
    alpha.mutable_at(static_cast<py::ssize_t>(k)) = run.rows[k].alpha;
  }
  const tx::RampReport& r = run.report;
  py::dict report;
  report["finger"] = r.finger;
  report["joints"] = r.joints;
  report["joint"] = r.joint;
  report["f_min"] = r.f_min;
  report["f_max"] = r.f_max;
  report["peak"] = r.peak;
  report["planning_f_min"] = r.planning_f_min;
  report["saturation_reference_torque"] = r.saturation_reference_torque;
  report["saturation_reference_torque_predicted"] = r.saturation_reference_torque_predicted;
  report["tension_min"] = r.tension_min;
  report["tension_max"] = r.tension_max;
  report["true_tension_min"] = r.true_tension_min;
  report["true_tension_max"] = r.true_tension_max;
  report["tensions_within_limits"] = tx::tensions_within_limits(r);
  report["max_abs_torque"] = r.max_abs_torque;
  report["max_abs_unramped_torque"] = r.max_abs_unramped_torque;
  report["kd"] = r.model.kd;
  py::dict out;
  out["t"] = t;
  out["tauref"] = columns(run.rows, &tx::RampRow::tau_ref, n);
  out["tau"] = columns(run.rows, &tx::RampRow::tau, n);
  out["f"] = columns(run.rows, &tx::RampRow::f, n + 1);
  out["f_d"] = columns(run.rows, &tx::RampRow::f_d, n + 1);
  out["f_true"] = columns(run.rows, &tx::RampRow::f_true, n + 1);
  out["x"] = columns(run.rows, &tx::RampRow::x, n + 1);
  out["alpha"] = alpha;
  out["report"] = report;
  return out;
}

}  // namespace

PYBIND11_MODULE(_tendon, m) {
  m.doc() = "tendon: the tendon map, tension distribution and experiments of tendon-driven fingers (SI units)";
  py::register_exception<tx::Error>(m, "FingerError", PyExc_ValueError);
  bind_control(m);

  py::enum_<tendon::SolveStatus>(m, "TdaStatus", "The outcome of one solve (tendon::SolveStatus)")
      .value("ok", tendon::SolveStatus::ok)
      .value("scaled", tendon::SolveStatus::scaled)
      .value("capped", tendon::SolveStatus::capped)
      .value("invalid_input", tendon::SolveStatus::invalid_input);

  py::class_<AnyMap, std::shared_ptr<AnyMap>>(m, "_Map",
                                              "The tendon map of a finger of n joints (1 to 6): R of shape (n, n + 1) "
                                              "[m]; ValueError with the library's reason if R is refused")
      .def(py::init(&make_map), py::arg("R"))
      .def_property_readonly("n", &AnyMap::n, "joints")
      .def_property_readonly("R", &AnyMap::R, "moment arms, (n, n + 1) [m]")
      .def_property_readonly("W", &AnyMap::W, "null-space row of R, unit length, all positive, (n + 1,)")
      .def_property_readonly("P", &AnyMap::P, "[R; W], (n + 1, n + 1)")
      .def_property_readonly("P_inv", &AnyMap::P_inv, "P^-1, (n + 1, n + 1)")
      .def_property_readonly("R_pinv", &AnyMap::R_pinv, "R^+, (n + 1, n) [1/m]")
      .def_property_readonly(
          "controllable", [](const AnyMap&) { return true; }, "always True: a refused map raises ValueError")
      .def("min_f_max_ratio", &AnyMap::w_ratio, "the least f_max / f_min that condition (15) allows");

  py::class_<AnyTda, std::shared_ptr<AnyTda>>(m, "_TensionDistribution")
      .def(py::init(&make_tda), py::arg("map"), py::arg("f_min"), py::arg("f_max"), py::arg("algorithm") = "exact",
           py::arg("max_iterations") = 3)
      .def_property_readonly("n", &AnyTda::n)
      .def(
          "_solve",
          [](const AnyTda& tda, py::array_t<double, py::array::c_style | py::array::forcecast> tau, int threads) {
            const auto rows = tau.shape(0);
            const auto n = tda.n();
            py::array_t<double> f({rows, static_cast<py::ssize_t>(n + 1)});
            py::array_t<double> alpha(rows);
            py::array_t<int> status(rows);
            const double* in = tau.data();
            double* fo = f.mutable_data();
            double* ao = alpha.mutable_data();
            int* so = status.mutable_data();
            {
              py::gil_scoped_release release;
              tda.solve(in, rows, fo, ao, so, threads);
            }
            return py::make_tuple(f, alpha, status);
          },
          py::arg("tau"), py::arg("threads") = 1)
      .def("_solve_one", [](const AnyTda& tda, py::array_t<double, py::array::c_style | py::array::forcecast> tau) {
        py::array_t<double> f(tda.n() + 1);
        double alpha = 0.0;
        const tendon::SolveStatus s = tda.solve_one(tau.data(), f.mutable_data(), alpha);
        return py::make_tuple(f, alpha, s);
      });

  m.def(
      "_load_finger",
      [](const std::string& path) {
        const tx::FingerSpec f = tx::load_finger(path);
        py::dict d;
        d["name"] = f.name;
        d["source"] = f.source;
        d["joints"] = f.joints;
        d["R"] = f.R;
        d["R_terms"] = f.R_terms;  // the arms' polynomial terms, q_j^1.. (empty: constant)
        d["f_min"] = f.f_min;
        d["f_max"] = f.f_max;
        d["stiffness"] = f.stiffness;
        d["step_deg"] = f.step_deg;
        return d;
      },
      py::arg("path"));

  m.def(
      "_step",
      [](const std::string& finger, const std::string& controller, double duration, bool ideal_sensors) {
        tx::StepSettings s;
        s.finger = tx::load_finger(finger);
        if (controller == "tendon")
          s.law = tx::Law::tendon_space;
        else if (controller != "joint")
          throw py::value_error("controller: expected 'joint' or 'tendon', got '" + controller + "'");
        s.duration = duration;
        s.ideal_sensors = ideal_sensors;
        tx::StepRun run;
        {
          py::gil_scoped_release release;
          run = tx::run_step(s);
        }
        return step_run(run);
      },
      py::arg("finger") = "r2-index", py::arg("controller") = "joint", py::arg("duration") = 8.0,
      py::arg("ideal_sensors") = false);

  m.def(
      "_torque_ramp",
      [](const std::string& finger, double duration, bool ideal_sensors, bool floor, double kd) {
        tx::RampSettings s;
        s.finger = tx::load_finger(finger);
        s.duration = duration;
        s.ideal_sensors = ideal_sensors;
        s.floor = floor;
        s.kd = kd;
        tx::RampRun run;
        {
          py::gil_scoped_release release;
          run = tx::run_torque_ramp(s);
        }
        return ramp_run(run);
      },
      py::arg("finger"), py::arg("duration"), py::arg("ideal_sensors"), py::arg("floor"), py::arg("kd"));
}
