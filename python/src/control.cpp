// The Python package's controllers, simulated finger and gain design: either
// law for 1 to 6 joints behind one interface, built from a finger file (the
// configuration the experiments run) or from a map, limits and settings;
// the simulated plant of a finger file; tendon::design_gains as tune runs it.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <tendon/tendon.hpp>

#include "bindings.hpp"
#include "tendon/experiments/common.hpp"
#include "tendon/experiments/experiments.hpp"
#include "tendon/experiments/finger.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "tendon/experiments/settings_io.hpp"
#include "tendon/experiments/shapes.hpp"

namespace py = pybind11;
namespace tx = tendon::experiments;

namespace tendon_python {
namespace {

using Eigen::VectorXd;

// What one tick computes, as dynamic vectors.
struct TickOutput {
  VectorXd u, f_d, tau_d;
  double alpha = 0.0, margin = 0.0;
  int saturated = 0;
  tendon::ControlStatus status = tendon::ControlStatus::ok;
};

// A controller of either law and any N.
class AnyController {
 public:
  virtual ~AnyController() = default;
  virtual int n() const = 0;
  virtual std::string law() const = 0;
  virtual double f_min() const = 0;
  virtual double f_max() const = 0;
  virtual TickOutput update(const VectorXd& tension, const VectorXd& velocity, const VectorXd& angle,
                            const VectorXd& q_d, const VectorXd& tau_d, bool torque_mode, double interval) = 0;
  virtual VectorXd preload_tensions() const = 0;
  virtual void reset() = 0;
  virtual std::string settings() const = 0;  // settings_json's text
};

// The first field of `config` whose value its rule refuses, as
// "gains.kp = -1", for a refusal that names what the user wrote.
template <class Config>
std::string first_refused_field(const Config& config) {
  std::string found;
  tendon::for_each_field(config, [&](const tendon::FieldInfo& f, const auto& v) {
    using T = std::decay_t<decltype(v)>;
    if (!found.empty()) return;
    // The field's own rule, as create() checks it (tendon::detail::FieldCheck).
    auto bad = [&](double x) {
      tendon::detail::FieldCheck<double> one;
      one.value(f, x);
      return one.result() != tendon::ControllerConfigStatus::ok;
    };
    const std::string name = tx::settings_detail::path(f);
    auto shown = [](double x) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", x);
      return std::string(buf);
    };
    if constexpr (std::is_arithmetic_v<T>) {
      if (bad(static_cast<double>(v))) found = name + " = " + shown(static_cast<double>(v));
    } else if constexpr (!std::is_enum_v<T>) {
      for (Eigen::Index i = 0; i < v.size() && found.empty(); ++i)
        if (bad(static_cast<double>(v(i)))) found = name + "[" + std::to_string(i) + "] = " + shown(v(i));
    }
  });
  return found;
}

template <class Controller>
class ControllerN final : public AnyController {
 public:
  static constexpr int N = Controller::kJoints;
  using Arms = std::optional<tendon::PoseMap<N, double, tx::kMaxArmOrder>>;
  ControllerN(Controller c, std::string law, tendon::TensionLimits<double> limits, Arms arms)
      : c_(std::move(c)), law_(std::move(law)), limits_(limits), arms_(std::move(arms)) {}
  int n() const override { return N; }
  std::string law() const override { return law_; }
  double f_min() const override { return limits_.f_min; }
  double f_max() const override { return limits_.f_max; }
  TickOutput update(const VectorXd& tension, const VectorXd& velocity, const VectorXd& angle, const VectorXd& q_d,
                    const VectorXd& tau_d, bool torque_mode, double interval) override {
    in_.tension = tension;
    in_.actuator_velocity = velocity;
    in_.joint_angle = angle;
    in_.interval = interval;
    ref_.mode = torque_mode ? tendon::ControlMode::torque : tendon::ControlMode::stiffness;
    ref_.q_d = q_d;
    ref_.tau_d = tau_d;
    TickOutput o;
    o.status = arms_ ? c_.update(*arms_, in_, ref_, out_) : c_.update(in_, ref_, out_);
    o.u = out_.u;
    o.f_d = out_.f_d;
    o.tau_d = out_.tau_d;
    o.alpha = out_.tda.alpha;
    o.margin = out_.margin;
    o.saturated = out_.saturated;
    return o;
  }
  VectorXd preload_tensions() const override { return c_.preload_tensions(); }
  void reset() override { c_.reset(); }
  std::string settings() const override { return tx::settings_json(c_.config()).dump(); }

 private:
  Controller c_;
  std::string law_;
  tendon::TensionLimits<double> limits_;  // as given: the controller's own TDA plans at the floor
  Arms arms_;                             // a finger whose moment arms change with the pose: followed each tick
  typename Controller::Input in_;
  typename Controller::Reference ref_;
  typename Controller::Output out_;
};

// Reads the user's settings into the configuration, then builds the
// controller; ValueError naming the field create() refuses.
template <class Controller, class Tda>
std::shared_ptr<AnyController> build(
    const Tda& tda, typename Controller::Config config, const std::string& settings, const std::string& law,
    std::optional<tendon::PoseMap<Controller::kJoints, double, tx::kMaxArmOrder>> arms) {
  if (!settings.empty()) tx::read_settings(nlohmann::json::parse(settings), config, "settings");
  tendon::ControllerConfigStatus status = tendon::ControllerConfigStatus::ok;
  std::optional<Controller> c = Controller::create(tda, config, status);
  if (!c) {
    const std::string field = first_refused_field(config);
    throw py::value_error("settings refused: " + std::string(tendon::to_string(status)) +
                          (field.empty() ? std::string() : " (" + field + ")"));
  }
  return std::make_shared<ControllerN<Controller>>(std::move(*c), law, tda.limits(), std::move(arms));
}

bool tendon_law(const std::string& law) {
  if (law == "tendon") return true;
  if (law != "joint") throw py::value_error("law: expected 'joint' or 'tendon', got '" + law + "'");
  return false;
}

std::shared_ptr<AnyController> controller_from_finger(const std::string& finger, const std::string& law, double f_min,
                                                      double f_max, bool floor, const std::string& settings) {
  const bool tendon_space = tendon_law(law);
  const tx::FingerSpec f = tx::load_finger(finger);
  if (f_min < 0.0) f_min = f.f_min;  // as the experiments take them
  if (f_max < 0.0) f_max = f.f_max;
  return tx::with_joints(f.n(), [&](auto k) {
    constexpr int N = decltype(k)::value;
    tx::SetupT<N> s = tx::make_setup<N>(f, f_min, f_max, tx::GainRule::fastest_pole, 4.0, false);
    if (!floor) tx::without_floor(s);
    if (tendon_space)
      return build<tendon::TendonSpaceController<N, double>>(s.tda, s.tendon_config, settings, law, s.arms);
    return build<tendon::JointSpaceController<N, double>>(s.tda, s.joint_config, settings, law, s.arms);
  });
}

std::shared_ptr<AnyController> controller_from_map(const AnyMap& map, const std::string& law, double f_min,
                                                   double f_max, const std::string& settings) {
  const bool tendon_space = tendon_law(law);
  return dispatch(map.n(), [&](auto k) -> std::shared_ptr<AnyController> {
    constexpr int N = decltype(k)::value;
    const auto& m = map_of<N>(map);
    tendon::LimitsStatus ls = tendon::LimitsStatus::ok;
    auto tda = tendon::TensionDistribution<N, double>::create(m, {f_min, f_max}, {}, &ls);
    if (!tda) throw py::value_error(std::string("limits refused: ") + tendon::to_string(ls));
    if (tendon_space) return build<tendon::TendonSpaceController<N, double>>(*tda, {}, settings, law, std::nullopt);
    return build<tendon::JointSpaceController<N, double>>(*tda, {}, settings, law, std::nullopt);
  });
}

// The field paths of a law's configuration ("gains.kp", "dt"), for the
// keyword arguments of tendon.Controller.
std::vector<std::string> field_paths(const std::string& law) {
  std::vector<std::string> out;
  auto walk = [&](auto config) {
    tendon::for_each_field(config, [&](const tendon::FieldInfo& f, const auto&) {
      out.push_back(*f.block != '\0' ? std::string(f.block) + "." + f.name : std::string(f.name));
    });
  };
  if (tendon_law(law))
    walk(tendon::TendonSpaceController<1, double>::Config{});
  else
    walk(tendon::JointSpaceController<1, double>::Config{});
  return out;
}

// The simulated plant of any N, with the setup it was built from.
struct Readings {
  VectorXd tension, actuator_position, actuator_velocity, joint_angle;
  double time = 0.0;
};
struct State {
  VectorXd x, xdot, current, voltage, tension, stretch, q, qdot, tendon_torque, external_torque;
  double time = 0.0;
};

class AnyPlant {
 public:
  virtual ~AnyPlant() = default;
  virtual int n() const = 0;
  virtual void step(const VectorXd& u, double dt) = 0;
  virtual Readings sensors() const = 0;
  virtual State state() const = 0;
  virtual void preload(const AnyController& c) = 0;
  virtual void reset() = 0;
  virtual void set_external_torque(const VectorXd& tau) = 0;
  virtual VectorXd tendon_stiffness() const = 0;
};

template <int N>
class PlantN final : public AnyPlant {
 public:
  explicit PlantN(tx::SetupT<N> s) : setup_(std::move(s)), plant_(setup_.plant) {}
  int n() const override { return N; }
  void step(const VectorXd& u, double dt) override { plant_.step(u, dt); }
  Readings sensors() const override {
    const auto& r = plant_.sensors();
    return {r.tension, r.actuator_position, r.actuator_velocity, r.joint_angle, r.time};
  }
  State state() const override {
    const auto& s = plant_.state();
    return {s.x, s.xdot, s.current,       s.voltage,         s.tension, s.stretch,
            s.q, s.qdot, s.tendon_torque, s.external_torque, s.time};
  }
  // As the experiments start a run: the TDA's preload, then the
  // controller's rest tensions (tendon::experiments::preload).
  void preload(const AnyController& c) override {
    if (c.n() != N)
      throw py::value_error("controller: a controller of " + std::to_string(c.n()) + " joints for a plant of " +
                            std::to_string(N));
    tx::preload(plant_, setup_);
    const VectorXd f = c.preload_tensions();
    Eigen::Matrix<double, N + 1, 1> x;
    for (int i = 0; i < N + 1; ++i) x(i) = f(i) / setup_.plant.tendon_stiffness(i);
    plant_.set_actuator_position(x);
  }
  void reset() override { plant_.reset(); }
  void set_external_torque(const VectorXd& tau) override { plant_.set_external_torque(tau); }
  VectorXd tendon_stiffness() const override { return setup_.plant.tendon_stiffness; }

 private:
  tx::SetupT<N> setup_;
  tendon::sim::Plant<N> plant_;
};

std::shared_ptr<AnyPlant> plant_from_finger(const std::string& finger, bool ideal_sensors, double friction) {
  const tx::FingerSpec f = tx::load_finger(finger);
  return tx::with_joints(f.n(), [&](auto k) -> std::shared_ptr<AnyPlant> {
    constexpr int N = decltype(k)::value;
    tx::SetupT<N> s = tx::make_setup<N>(f, f.f_min, f.f_max, tx::GainRule::fastest_pole, 4.0, ideal_sensors);
    s.plant.sheath_friction.setConstant(friction);
    return std::make_shared<PlantN<N>>(std::move(s));
  });
}

py::dict design(const std::string& finger, const VectorXd& joint_poles, double internal_pole, double rate_hz) {
  const tx::FingerSpec f = tx::load_finger(finger);
  tx::DesignInput in = tx::design_input(f, rate_hz);
  if (joint_poles.size() == 1) {  // one pole for every joint, as tune --pole
    in.joint_poles = Eigen::VectorXd::Constant(f.n(), joint_poles(0));
  } else if (joint_poles.size() > 0) {
    if (joint_poles.size() != f.n())
      throw py::value_error("joint_poles: expected " + std::to_string(f.n()) + " poles, got " +
                            std::to_string(joint_poles.size()));
    in.joint_poles = joint_poles;
  }
  if (internal_pole > 0.0) in.internal_pole = internal_pole;
  const tx::DesignResult d = tx::design_gains(in);
  if (d.status != "ok") throw py::value_error(f.source + ": gain design refused the input (" + d.status + ")");
  py::dict joint, tendon_law_gains, gains, predicted, checks, out;
  joint["kp"] = d.joint_kp;
  joint["kp_internal"] = d.joint_kp_internal;
  joint["kd"] = d.joint_kd;
  tendon_law_gains["kp"] = d.tendon_kp;
  tendon_law_gains["kd"] = d.tendon_kd;
  gains["joint"] = joint;
  gains["tendon"] = tendon_law_gains;
  predicted["joint_space_poles"] = d.joint_space_poles;
  predicted["tendon_space_poles"] = d.tendon_space_poles;
  predicted["torque_loop_poles"] = d.torque_loop_poles;
  predicted["internal_pole"] = d.internal_pole;
  predicted["tension_pole"] = d.tension_pole;
  checks["loop_separation"] = d.loop_separation;
  checks["mechanical_margin"] = d.mechanical_margin;
  checks["max_pole_dt"] = d.max_pole_dt;
  out["targets"] = py::dict(py::arg("joint_poles") = in.joint_poles, py::arg("internal_pole") = in.internal_pole,
                            py::arg("sample_rate") = rate_hz);
  out["gains"] = gains;
  out["predicted"] = predicted;
  out["checks"] = checks;
  out["warnings"] = d.warnings;
  return out;
}

}  // namespace

void bind_control(py::module_& m) {
  py::enum_<tendon::ControlStatus>(m, "ControlStatus", "The outcome of one tick (tendon::ControlStatus)")
      .value("ok", tendon::ControlStatus::ok)
      .value("scaled", tendon::ControlStatus::scaled)
      .value("capped", tendon::ControlStatus::capped)
      .value("sensor_fault", tendon::ControlStatus::sensor_fault)
      .value("reference_fault", tendon::ControlStatus::reference_fault)
      .value("pose_fault", tendon::ControlStatus::pose_fault);

  py::class_<TickOutput>(m, "ControlOutput", "What one tick computes")
      .def_readonly("u", &TickOutput::u, "motor voltages, (n + 1,) [V]")
      .def_readonly("f_d", &TickOutput::f_d, "desired tensions, (n + 1,) [N]")
      .def_readonly("tau_d", &TickOutput::tau_d, "requested torque before the TDA, (n,) [N*m]")
      .def_readonly("alpha", &TickOutput::alpha, "the TDA's torque scale in [0, 1]")
      .def_readonly("margin", &TickOutput::margin, "the tension floor's margin along W this tick [N]")
      .def_readonly("saturated", &TickOutput::saturated, "motor commands limited this tick")
      .def_readonly("status", &TickOutput::status, "a ControlStatus")
      .def("__repr__", [](const TickOutput& o) {
        return "ControlOutput(status=" + std::string(tendon::to_string(o.status)) +
               ", alpha=" + std::to_string(o.alpha) + ")";
      });

  py::class_<AnyController, std::shared_ptr<AnyController>>(m, "_Controller")
      .def_property_readonly("n", &AnyController::n)
      .def_property_readonly("law", &AnyController::law)
      .def_property_readonly("f_min", &AnyController::f_min)
      .def_property_readonly("f_max", &AnyController::f_max)
      .def("_update", &AnyController::update)
      .def("preload_tensions", &AnyController::preload_tensions)
      .def("reset", &AnyController::reset)
      .def("_settings", &AnyController::settings);
  m.def("_controller_from_finger", &controller_from_finger);
  m.def("_controller_from_map", &controller_from_map);
  m.def("_field_paths", &field_paths);

  py::class_<Readings>(m, "Readings", "What the controllers read from the simulated finger")
      .def_readonly("tension", &Readings::tension, "load cells, (n + 1,) [N]")
      .def_readonly("actuator_position", &Readings::actuator_position, "actuator travel, (n + 1,) [m]")
      .def_readonly("actuator_velocity", &Readings::actuator_velocity, "(n + 1,) [m/s]")
      .def_readonly("joint_angle", &Readings::joint_angle, "(n,) [rad]")
      .def_readonly("time", &Readings::time, "[s]");
  py::class_<State>(m, "PlantState", "The simulated finger's true state")
      .def_readonly("x", &State::x, "actuator position, (n + 1,) [m]")
      .def_readonly("xdot", &State::xdot, "actuator velocity, (n + 1,) [m/s]")
      .def_readonly("current", &State::current, "motor current, (n + 1,) [A]")
      .def_readonly("voltage", &State::voltage, "command after saturation, (n + 1,) [V]")
      .def_readonly("tension", &State::tension, "true tension, (n + 1,) [N]")
      .def_readonly("stretch", &State::stretch, "x - R^T q, negative when slack, (n + 1,) [m]")
      .def_readonly("q", &State::q, "joint angles, (n,) [rad]")
      .def_readonly("qdot", &State::qdot, "joint velocities, (n,) [rad/s]")
      .def_readonly("tendon_torque", &State::tendon_torque, "R f, (n,) [N*m]")
      .def_readonly("external_torque", &State::external_torque, "(n,) [N*m]")
      .def_readonly("time", &State::time, "[s]");
  py::class_<AnyPlant, std::shared_ptr<AnyPlant>>(m, "_Plant")
      .def_property_readonly("n", &AnyPlant::n)
      .def("_step", &AnyPlant::step)
      .def("sensors", &AnyPlant::sensors, "the readings after the last step (a Readings)")
      .def("state", &AnyPlant::state, "the true state after the last step (a PlantState)")
      .def("preload", &AnyPlant::preload, py::arg("controller"),
           "at rest with the tensions the controller asks for at rest, as the experiments start a run")
      .def("reset", &AnyPlant::reset, "q = 0, zero stretch, at rest; the noise reseeded")
      .def("_set_external_torque", &AnyPlant::set_external_torque)
      .def_property_readonly("tendon_stiffness", &AnyPlant::tendon_stiffness, "(n + 1,) [N/m]");
  m.def("_plant_from_finger", &plant_from_finger);
  m.def("_design_gains", &design);
}

}  // namespace tendon_python
