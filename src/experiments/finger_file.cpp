#include "tendon/experiments/finger_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "finger_r2_index.hpp"  // generated: kR2IndexFingerJson
#include "tendon/experiments/shapes.hpp"

namespace tendon::experiments {

namespace {

using nlohmann::json;

std::string type_name(const json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "a list";
  return "an object";
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

// Reads one finger file, failing with the file and the key path.
class Reader {
 public:
  // defaults == nullptr: every key must be given (the built-in finger).
  Reader(std::string source, const FingerSpec* defaults)
      : source_(std::move(source)), d_(defaults ? defaults : &none_), complete_(defaults == nullptr) {}

  FingerSpec read(const json& top) {
    if (!top.is_object()) fail("", "the file must hold one JSON object, got " + type_name(top));
    check_keys(top, "",
               {"name", "joints", "R", "f_min", "f_max", "stiffness", "step_deg", "torque_ramp", "faults", "actuators",
                "tendons", "finger", "surface", "sensors", "tolerances", "gains"});
    FingerSpec f;
    f.source = source_;
    read_map(top, f);
    const int n = f.n();
    // A refused map is reported with the library's reason.
    const MapSource src = map_source(f);
    const MapFacts facts = map_facts(src);
    f.f_min = number(required(top, "f_min"), "f_min");
    f.f_max = number(required(top, "f_max"), "f_max");
    if (f.f_min < 0.0) fail("f_min", "must be at least 0 N (a tendon cannot push), got " + str(f.f_min));
    if (!(f.f_max > f.f_min)) fail("f_max", "must be above f_min (" + str(f.f_min) + " N), got " + str(f.f_max));
    if (f.f_max < f.f_min * facts.w_ratio)
      fail("f_max", "condition (15) needs f_max / f_min >= max w_i / w_j = " + str(facts.w_ratio) +
                        " for this map, so f_max >= " + str(f.f_min * facts.w_ratio) + " N; got " + str(f.f_max));
    f.stiffness = per_joint(required(top, "stiffness"), "stiffness", n, Sign::positive);

    f.name = top.contains("name") ? text(top["name"], "name") : source_name();
    if (top.contains("joints")) {
      const json& j = top["joints"];
      if (!j.is_array() || static_cast<int>(j.size()) != n)
        fail("joints", "expected a list of " + std::to_string(n) + " names, got " + type_name(j));
      for (std::size_t i = 0; i < j.size(); ++i) f.joints.push_back(text(j[i], "joints[" + std::to_string(i) + "]"));
    } else {
      use_default("joints");
      for (int i = 0; i < n; ++i)
        f.joints.push_back(n == d_->n() ? d_->joints[static_cast<std::size_t>(i)] : "joint " + std::to_string(i));
    }
    f.step_deg = optional_joints(top, "step_deg", n, Sign::any, &d_->step_deg);
    read_ramp(top, f);
    read_faults(top, f);
    read_actuators(top, f);
    read_tendons(top, f);
    read_links(top, f);
    check_pose_map(f);
    read_surface(top, f);
    read_sensors(top, f);
    read_tolerances(top, f);
    read_gains(top, f);
    // A block left out entirely is named once, not key by key.
    for (const char* b : {"finger", "surface", "sensors", "tolerances"}) {
      if (top.contains(b)) continue;
      const std::string prefix = std::string(b) + ".";
      const auto first = std::find_if(defaulted_.begin(), defaulted_.end(),
                                      [&](const std::string& k) { return k.rfind(prefix, 0) == 0; });
      if (first == defaulted_.end()) continue;
      const auto at = defaulted_.insert(first, b);
      defaulted_.erase(
          std::remove_if(at + 1, defaulted_.end(), [&](const std::string& k) { return k.rfind(prefix, 0) == 0; }),
          defaulted_.end());
    }
    f.defaulted = defaulted_;
    plausibility(f);
    return f;
  }

 private:
  enum class Sign { any, nonnegative, positive };

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw Error(source_ + ": " + (path.empty() ? "" : path + ": ") + what);
  }

  static std::string str(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
  }

  std::string source_name() const {
    std::string s = source_;
    const auto slash = s.find_last_of('/');
    if (slash != std::string::npos) s = s.substr(slash + 1);
    const auto dot = s.rfind(".json");
    if (dot != std::string::npos && dot + 5 == s.size()) s.resize(dot);
    return s;
  }

  void check_keys(const json& obj, const std::string& path, const std::vector<std::string>& known) const {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      if (std::find(known.begin(), known.end(), it.key()) == known.end())
        fail(path.empty() ? it.key() : path + "." + it.key(),
             "unknown key (known" + (path.empty() ? std::string() : " in " + path) + ": " + join(known, ", ") + ")");
    }
  }

  const json& required(const json& obj, const std::string& key) const {
    if (!obj.contains(key)) fail(key, "missing (a required key)");
    return obj[key];
  }

  std::string text(const json& j, const std::string& path) const {
    if (!j.is_string()) fail(path, "expected a string, got " + type_name(j));
    return j.get<std::string>();
  }

  double number(const json& j, const std::string& path, Sign sign = Sign::any) const {
    if (!j.is_number()) fail(path, "expected a number, got " + type_name(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(path, "not finite");
    if (sign == Sign::positive && !(v > 0.0)) fail(path, "must be positive, got " + str(v));
    if (sign == Sign::nonnegative && !(v >= 0.0)) fail(path, "must be at least 0, got " + str(v));
    return v;
  }

  // A list of `size` numbers, or one number for all of them.
  Eigen::VectorXd vector(const json& j, const std::string& path, int size, Sign sign, const char* what) const {
    Eigen::VectorXd v(size);
    if (j.is_number()) {
      v.setConstant(number(j, path, sign));
      return v;
    }
    if (!j.is_array()) fail(path, "expected a list of " + std::to_string(size) + " " + what + ", got " + type_name(j));
    if (static_cast<int>(j.size()) != size)
      fail(path, "expected " + std::to_string(size) + " " + what + ", got " + std::to_string(j.size()));
    for (int i = 0; i < size; ++i)
      v(i) = number(j[static_cast<std::size_t>(i)], path + "[" + std::to_string(i) + "]", sign);
    return v;
  }

  Eigen::VectorXd per_joint(const json& j, const std::string& path, int n, Sign sign) const {
    return vector(j, path, n, sign, n == 1 ? "value (one per joint)" : "values (one per joint)");
  }

  // The default of a per-joint value: the defaults' own for their N, else
  // their proximal joint's (index 1, or 0 for a one-joint default) for every joint.
  static Eigen::VectorXd joint_default(const Eigen::VectorXd& d, int n) {
    if (d.size() == n) return d;
    return Eigen::VectorXd::Constant(n, d(std::min<Eigen::Index>(1, d.size() - 1)));
  }
  static Eigen::VectorXd tendon_default(const Eigen::VectorXd& d, int m) {
    if (d.size() == m) return d;
    return Eigen::VectorXd::Constant(m, d(0));
  }

  Eigen::VectorXd optional_joints(const json& obj, const std::string& key, int n, Sign sign, const Eigen::VectorXd* def,
                                  const std::string& prefix = "") {
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (obj.contains(key)) return per_joint(obj[key], path, n, sign);
    use_default(path);
    return joint_default(*def, n);
  }

  void read_map(const json& top, FingerSpec& f) const {
    const json& r = required(top, "R");
    if (!r.is_array() || r.empty())
      fail("R", "expected N rows (one per joint) of N+1 signed radii in metres, got " + type_name(r));
    const int n = static_cast<int>(r.size());
    if (n > kMaxJoints)
      fail("R", std::to_string(n) + " rows (joints); tendon-sim handles 1 to " + std::to_string(kMaxJoints));
    f.R.resize(n, n + 1);
    // An entry is a number (a constant arm [m]) or the coefficients of a
    // polynomial in its joint's angle, lowest power first ([m/rad^c]).
    std::vector<std::vector<std::vector<double>>> terms(static_cast<std::size_t>(n));
    std::size_t order = 0;
    for (int i = 0; i < n; ++i) {
      const json& row = r[static_cast<std::size_t>(i)];
      const std::string path = "R[" + std::to_string(i) + "]";
      if (!row.is_array() || static_cast<int>(row.size()) != n + 1)
        fail(path, "expected " + std::to_string(n + 1) + " radii (N+1 tendons for N = " + std::to_string(n) +
                       " joints), got " + (row.is_array() ? std::to_string(row.size()) + " values" : type_name(row)));
      for (int k = 0; k < n + 1; ++k) {
        const json& e = row[static_cast<std::size_t>(k)];
        const std::string at = path + "[" + std::to_string(k) + "]";
        std::vector<double> c;
        if (e.is_array()) {
          if (e.empty() || e.size() > static_cast<std::size_t>(kMaxArmOrder) + 1)
            fail(at, "expected a number [m] or 1 to " + std::to_string(kMaxArmOrder + 1) +
                         " polynomial coefficients in the joint's angle [m/rad^c], lowest power first, got " +
                         std::to_string(e.size()));
          for (std::size_t p = 0; p < e.size(); ++p) c.push_back(number(e[p], at + "[" + std::to_string(p) + "]"));
        } else {
          c.push_back(number(e, at));
        }
        while (c.size() > 1 && c.back() == 0.0) c.pop_back();
        order = std::max(order, c.size() - 1);
        f.R(i, k) = c[0];
        terms[static_cast<std::size_t>(i)].push_back(c);
      }
    }
    f.R_terms.assign(order, Eigen::MatrixXd::Zero(n, n + 1));
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < n + 1; ++k) {
        const std::vector<double>& c = terms[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
        for (std::size_t p = 1; p < c.size(); ++p) f.R_terms[p - 1](i, k) = c[p];
      }
  }

  // Arms that change with the pose: the map over the joint range, and (15)
  // at its worst pose.
  void check_pose_map(const FingerSpec& f) const {
    if (!f.pose_dependent()) return;
    with_joints(f.n(), [&](auto k) {
      constexpr int N = decltype(k)::value;
      typename tendon::PoseMap<N, double, kMaxArmOrder>::Check check;
      const auto pm = pose_map<N>(f, &check);
      if (!pm) {
        std::string pose;
        for (int j = 0; j < N; ++j) pose += (j ? ", " : "") + str(check.pose(j) * 180.0 / tendon::sim::kPi);
        fail("R", std::string("the moment arms at q = (") + pose + ") deg are refused (" +
                      tendon::to_string(check.status) +
                      ") within the joint range (finger.q_min_deg .. finger.q_max_deg); a finger must be "
                      "tendon-controllable at every pose it can reach");
      }
      if (f.f_max < f.f_min * pm->max_w_ratio())
        fail("f_max", "condition (15) over the joint range needs f_max / f_min >= " + str(pm->max_w_ratio()) +
                          " (the largest max w_i / w_j of the moment arms over the range), so f_max >= " +
                          str(f.f_min * pm->max_w_ratio()) + " N; got " + str(f.f_max));
    });
  }

  void read_actuators(const json& top, FingerSpec& f) {
    const int m = f.n() + 1;
    if (!top.contains("actuators")) {
      use_default("actuators");
      f.actuators = m == static_cast<int>(d_->actuators.size())
                        ? d_->actuators
                        : std::vector<tendon::sim::MotorParams>(static_cast<std::size_t>(m), d_->actuators.front());
      return;
    }
    const tendon::sim::MotorParams base = complete_ ? tendon::sim::MotorParams{} : d_->actuators.front();
    f.actuators.assign(static_cast<std::size_t>(m), base);
    const json& a = top["actuators"];
    if (a.is_object()) {
      tendon::sim::MotorParams p = base;
      read_motor(a, "actuators", p);
      f.actuators.assign(static_cast<std::size_t>(m), p);
      return;
    }
    if (!a.is_array() || static_cast<int>(a.size()) != m)
      fail("actuators", "expected one object for all tendons or a list of " + std::to_string(m) + ", got " +
                            (a.is_array() ? std::to_string(a.size()) + " entries" : type_name(a)));
    for (int i = 0; i < m; ++i) {
      const std::string path = "actuators[" + std::to_string(i) + "]";
      if (!a[static_cast<std::size_t>(i)].is_object())
        fail(path, "expected an object, got " + type_name(a[static_cast<std::size_t>(i)]));
      read_motor(a[static_cast<std::size_t>(i)], path, f.actuators[static_cast<std::size_t>(i)]);
    }
  }

  void read_motor(const json& a, const std::string& path, tendon::sim::MotorParams& p) {
    struct Field {
      const char* key;
      double tendon::sim::MotorParams::*member;
      Sign sign;
    };
    static const Field fields[] = {
        {"resistance", &tendon::sim::MotorParams::resistance, Sign::positive},
        {"inductance", &tendon::sim::MotorParams::inductance, Sign::positive},
        {"torque_constant", &tendon::sim::MotorParams::torque_constant, Sign::positive},
        {"back_emf_constant", &tendon::sim::MotorParams::back_emf_constant, Sign::nonnegative},
        {"rotor_inertia", &tendon::sim::MotorParams::rotor_inertia, Sign::nonnegative},
        {"gear_inertia", &tendon::sim::MotorParams::gear_inertia, Sign::nonnegative},
        {"viscous_friction", &tendon::sim::MotorParams::viscous_friction, Sign::nonnegative},
        {"gear_ratio", &tendon::sim::MotorParams::gear_ratio, Sign::positive},
        {"screw_lead", &tendon::sim::MotorParams::screw_lead, Sign::positive},
        {"rated_voltage", &tendon::sim::MotorParams::rated_voltage, Sign::positive},
        {"current_limit", &tendon::sim::MotorParams::current_limit, Sign::positive},
    };
    std::vector<std::string> known;
    for (const Field& fd : fields) known.push_back(fd.key);
    known.push_back("spool_radius");
    check_keys(a, path, known);
    // A spool of radius r after the gearhead travels r per output radian,
    // as a screw of lead 2 pi r does.
    const bool spool = a.contains("spool_radius");
    if (spool) {
      if (a.contains("screw_lead"))
        fail(path + ".spool_radius", "give screw_lead (a ball screw) or spool_radius (a spool), not both");
      p.screw_lead = 2.0 * tendon::sim::kPi * number(a["spool_radius"], path + ".spool_radius", Sign::positive);
    }
    for (const Field& fd : fields) {
      if (spool && fd.member == &tendon::sim::MotorParams::screw_lead) continue;
      if (a.contains(fd.key)) {
        p.*fd.member = number(a[fd.key], path + "." + fd.key, fd.sign);
      } else {
        note_default(path + "." + fd.key);
      }
    }
    if (!(tendon::sim::shaft_inertia(p) > 0.0))
      fail(path + ".rotor_inertia", "rotor_inertia + gear_inertia must be positive");
  }

  // Per-tendon defaults of a block given in part are listed once per key.
  void note_default(const std::string& path) {
    std::string key = path;
    const auto open = key.find('[');
    if (open != std::string::npos) key.erase(open, key.find(']') - open + 1);
    if (std::find(defaulted_.begin(), defaulted_.end(), key) == defaulted_.end()) use_default(key);
  }

  void read_tendons(const json& top, FingerSpec& f) {
    const int m = f.n() + 1;
    if (!top.contains("tendons")) {
      use_default("tendons");
      f.tendon_stiffness = tendon_default(d_->tendon_stiffness, m);
      f.tendon_damping = tendon_default(d_->tendon_damping, m);
      return;
    }
    const json& t = top["tendons"];
    if (!t.is_object()) fail("tendons", "expected an object, got " + type_name(t));
    check_keys(t, "tendons", {"stiffness", "damping"});
    if (t.contains("stiffness")) {
      f.tendon_stiffness = vector(t["stiffness"], "tendons.stiffness", m, Sign::positive, "values (one per tendon)");
    } else {
      use_default("tendons.stiffness");
      f.tendon_stiffness = tendon_default(d_->tendon_stiffness, m);
    }
    if (t.contains("damping")) {
      f.tendon_damping = vector(t["damping"], "tendons.damping", m, Sign::nonnegative, "values (one per tendon)");
    } else {
      use_default("tendons.damping");
      f.tendon_damping = tendon_default(d_->tendon_damping, m);
    }
  }

  const json& block(const json& top, const std::string& key, const std::vector<std::string>& known) {
    static const json kEmpty = json::object();
    if (!top.contains(key)) return kEmpty;
    const json& b = top[key];
    if (!b.is_object()) fail(key, "expected an object, got " + type_name(b));
    check_keys(b, key, known);
    return b;
  }

  // Not defaulted from R2: a ramp left out is derived from this finger.
  void read_ramp(const json& top, FingerSpec& f) {
    const json& b = block(top, "torque_ramp", {"joint", "peak", "f_min", "f_max"});
    RampSpec& r = f.torque_ramp;
    if (b.contains("joint")) {
      r.joint = text(b["joint"], "torque_ramp.joint");
      if (std::find(f.joints.begin(), f.joints.end(), r.joint) == f.joints.end())
        fail("torque_ramp.joint", "'" + r.joint + "' is not one of the finger's joints");
    }
    if (b.contains("peak")) r.peak = number(b["peak"], "torque_ramp.peak", Sign::positive);
    if (b.contains("f_min")) r.f_min = number(b["f_min"], "torque_ramp.f_min", Sign::nonnegative);
    if (b.contains("f_max")) r.f_max = number(b["f_max"], "torque_ramp.f_max", Sign::positive);
    const double lo = r.f_min < 0.0 ? f.f_min : r.f_min, hi = r.f_max < 0.0 ? f.f_max : r.f_max;
    if (!(hi > lo)) fail("torque_ramp.f_max", "must be above f_min (" + str(lo) + " N), got " + str(hi));
  }

  // Not defaulted from R2 either: derived from this finger (FaultSpec).
  void read_faults(const json& top, FingerSpec& f) {
    const json& b = block(top, "faults", {"joint", "tendon", "impact", "light_impact", "surface_offset"});
    FaultSpec& s = f.faults;
    if (b.contains("joint")) {
      s.joint = text(b["joint"], "faults.joint");
      if (std::find(f.joints.begin(), f.joints.end(), s.joint) == f.joints.end())
        fail("faults.joint", "'" + s.joint + "' is not one of the finger's joints");
    }
    if (b.contains("tendon")) {
      const json& t = b["tendon"];
      if (!t.is_number_integer() || t.get<int>() < 0 || t.get<int>() > f.n())
        fail("faults.tendon", "expected a tendon index 0.." + std::to_string(f.n()) + ", got " + t.dump());
      s.tendon = t.get<int>();
    }
    if (b.contains("impact")) s.impact = number(b["impact"], "faults.impact", Sign::positive);
    if (b.contains("light_impact")) s.light_impact = number(b["light_impact"], "faults.light_impact", Sign::positive);
    if (b.contains("surface_offset"))
      s.surface_offset = number(b["surface_offset"], "faults.surface_offset", Sign::positive);
  }

  void read_links(const json& top, FingerSpec& f) {
    const int n = f.n();
    const json& b =
        block(top, "finger", {"inertia", "damping", "q_min_deg", "q_max_deg", "link_mass", "link_length", "link_axis"});
    f.inertia = optional_joints(b, "inertia", n, Sign::positive, &d_->inertia, "finger");
    // The serial chain of --plant mujoco-serial: link j turns about joint j.
    f.link_mass = optional_joints(b, "link_mass", n, Sign::positive, &d_->link_mass, "finger");
    f.link_length = optional_joints(b, "link_length", n, Sign::nonnegative, &d_->link_length, "finger");
    if (b.contains("link_axis")) {
      const json& a = b["link_axis"];
      if (!a.is_array() || static_cast<int>(a.size()) != n)
        fail("finger.link_axis", "expected " + std::to_string(n) + " axes (\"x\", \"y\" or \"z\"), one per joint");
      f.link_axis.clear();
      for (int j = 0; j < n; ++j) {
        const json& e = a[static_cast<std::size_t>(j)];
        if (!e.is_string() || (e != "x" && e != "y" && e != "z"))
          fail("finger.link_axis[" + std::to_string(j) + "]", "expected \"x\", \"y\" or \"z\", got " + e.dump());
        f.link_axis.push_back(e.get<std::string>()[0]);
      }
    } else {
      use_default("finger.link_axis");
      f.link_axis.assign(static_cast<std::size_t>(n), 'y');
      if (n == d_->n()) f.link_axis = d_->link_axis;
    }
    f.damping = optional_joints(b, "damping", n, Sign::nonnegative, &d_->damping, "finger");
    f.q_min_deg = optional_joints(b, "q_min_deg", n, Sign::any, &d_->q_min_deg, "finger");
    f.q_max_deg = optional_joints(b, "q_max_deg", n, Sign::any, &d_->q_max_deg, "finger");
    for (int j = 0; j < n; ++j) {
      if (f.q_min_deg(j) > 0.0)
        fail("finger.q_min_deg[" + std::to_string(j) + "]", "must be <= 0 (q = 0 is the start)");
      if (f.q_max_deg(j) < 0.0)
        fail("finger.q_max_deg[" + std::to_string(j) + "]", "must be >= 0 (q = 0 is the start)");
    }
  }

  void read_surface(const json& top, FingerSpec& f) {
    const int n = f.n();
    const json& b = block(top, "surface", {"normal", "offset", "stiffness", "damping"});
    f.surface_normal = optional_joints(b, "normal", n, Sign::any, &d_->surface_normal, "surface");
    f.surface_offset = scalar(b, "surface", "offset", Sign::any, d_->surface_offset);
    f.surface_stiffness = scalar(b, "surface", "stiffness", Sign::nonnegative, d_->surface_stiffness);
    f.surface_damping = scalar(b, "surface", "damping", Sign::nonnegative, d_->surface_damping);
  }

  double scalar(const json& b, const std::string& prefix, const std::string& key, Sign sign, double def) {
    if (b.contains(key)) return number(b[key], prefix + "." + key, sign);
    use_default(prefix + "." + key);
    return def;
  }

  void read_sensors(const json& top, FingerSpec& f) {
    const SensorSpec& d = d_->sensors;
    const json& b = block(top, "sensors",
                          {"ideal", "tension_noise", "tension_resolution", "tension_full_scale",
                           "encoder_counts_per_rev", "joint_noise", "joint_resolution"});
    SensorSpec& s = f.sensors;
    if (b.contains("ideal")) {
      if (!b["ideal"].is_boolean()) fail("sensors.ideal", "expected true or false, got " + type_name(b["ideal"]));
      s.ideal = b["ideal"].get<bool>();
    } else {
      s.ideal = d.ideal;
      use_default("sensors.ideal");
    }
    s.tension_noise = scalar(b, "sensors", "tension_noise", Sign::nonnegative, d.tension_noise);
    s.tension_resolution = scalar(b, "sensors", "tension_resolution", Sign::nonnegative, d.tension_resolution);
    s.tension_full_scale = scalar(b, "sensors", "tension_full_scale", Sign::positive, d.tension_full_scale);
    s.encoder_counts_per_rev =
        scalar(b, "sensors", "encoder_counts_per_rev", Sign::nonnegative, d.encoder_counts_per_rev);
    s.joint_noise = scalar(b, "sensors", "joint_noise", Sign::nonnegative, d.joint_noise);
    s.joint_resolution = scalar(b, "sensors", "joint_resolution", Sign::nonnegative, d.joint_resolution);
  }

  void read_tolerances(const json& top, FingerSpec& f) {
    const ToleranceSpec& d = d_->tolerances;
    const json& b =
        block(top, "tolerances",
              {"moment_arm", "tendon_stiffness", "dc_gain", "load_cell_gain", "load_cell_offset", "sheath_friction"});
    ToleranceSpec& t = f.tolerances;
    t.moment_arm = scalar(b, "tolerances", "moment_arm", Sign::nonnegative, d.moment_arm);
    t.tendon_stiffness = scalar(b, "tolerances", "tendon_stiffness", Sign::nonnegative, d.tendon_stiffness);
    t.dc_gain = scalar(b, "tolerances", "dc_gain", Sign::nonnegative, d.dc_gain);
    t.load_cell_gain = scalar(b, "tolerances", "load_cell_gain", Sign::nonnegative, d.load_cell_gain);
    t.load_cell_offset = scalar(b, "tolerances", "load_cell_offset", Sign::nonnegative, d.load_cell_offset);
    t.sheath_friction = scalar(b, "tolerances", "sheath_friction", Sign::nonnegative, d.sheath_friction);
    // A relative error of 100% or more leaves nothing to design for.
    for (const auto& [key, v] : {std::pair<const char*, double>{"moment_arm", t.moment_arm},
                                 {"tendon_stiffness", t.tendon_stiffness},
                                 {"dc_gain", t.dc_gain},
                                 {"load_cell_gain", t.load_cell_gain}})
      if (!(v < 1.0)) fail(std::string("tolerances.") + key, "must be below 1 (a relative error), got " + str(v));
  }

  void read_gains(const json& top, FingerSpec& f) {
    const int n = f.n();
    GainSpec& g = f.gains;
    if (!top.contains("gains")) {
      // Not an R2 value: the built-in finger has no gains block either, and
      // the experiments then take their --gain-rule; tune puts every joint at 4 rad/s.
      if (!complete_) defaulted_.push_back("gains");
      g.joint_poles = Eigen::VectorXd::Constant(n, 4.0);
      return;
    }
    const json& b = block(top, "gains", {"pole", "joint_poles", "internal_pole", "kd", "joint", "tendon"});
    g.given = true;
    const bool design =
        b.contains("pole") || b.contains("joint_poles") || b.contains("internal_pole") || b.contains("kd");
    const bool explicit_gains = b.contains("joint") || b.contains("tendon");
    if (design && explicit_gains)
      fail("gains",
           "give either design targets (pole or joint_poles, internal_pole, kd) or explicit gains (joint and "
           "tendon), not both");
    if (explicit_gains) {
      if (!b.contains("joint") || !b.contains("tendon"))
        fail("gains", "explicit gains need both blocks, joint {kp, kp_internal, kd} and tendon {kp, kd}");
      g.explicit_gains = true;
      const json& j = b["joint"];
      if (!j.is_object()) fail("gains.joint", "expected an object, got " + type_name(j));
      check_keys(j, "gains.joint", {"kp", "kp_internal", "kd"});
      g.joint_kp = per_joint(required_in(j, "gains.joint", "kp"), "gains.joint.kp", n, Sign::positive);
      g.joint_kp_internal =
          number(required_in(j, "gains.joint", "kp_internal"), "gains.joint.kp_internal", Sign::positive);
      g.joint_kd = number(required_in(j, "gains.joint", "kd"), "gains.joint.kd", Sign::nonnegative);
      const json& t = b["tendon"];
      if (!t.is_object()) fail("gains.tendon", "expected an object, got " + type_name(t));
      check_keys(t, "gains.tendon", {"kp", "kd"});
      g.tendon_kp = number(required_in(t, "gains.tendon", "kp"), "gains.tendon.kp", Sign::positive);
      g.tendon_kd = number(required_in(t, "gains.tendon", "kd"), "gains.tendon.kd", Sign::nonnegative);
      return;
    }
    if (b.contains("pole") && b.contains("joint_poles"))
      fail("gains", "give pole (every joint) or joint_poles (one per joint), not both");
    if (b.contains("joint_poles")) {
      g.joint_poles = per_joint(b["joint_poles"], "gains.joint_poles", n, Sign::positive);
    } else {
      const double p = b.contains("pole") ? number(b["pole"], "gains.pole", Sign::positive) : 4.0;
      if (!b.contains("pole")) use_default("gains.pole");
      g.joint_poles = Eigen::VectorXd::Constant(n, p);
    }
    g.internal_pole =
        b.contains("internal_pole") ? number(b["internal_pole"], "gains.internal_pole", Sign::positive) : 0.0;
    g.kd = b.contains("kd") ? number(b["kd"], "gains.kd", Sign::positive) : 0.0;
  }

  const json& required_in(const json& obj, const std::string& path, const std::string& key) const {
    if (!obj.contains(key)) fail(path + "." + key, "missing (a required key)");
    return obj[key];
  }

  // Valid but unlikely: say so, so that a unit slip does not pass unseen.
  void plausibility(FingerSpec& f) const {
    auto warn = [&](const std::string& s) { f.warnings.push_back(source_ + ": " + s); };
    Eigen::Index jm = 0, im = 0;
    const double r_max = f.R.cwiseAbs().maxCoeff(&jm, &im);
    if (r_max > kMaxMomentArm)
      fail("R[" + std::to_string(jm) + "][" + std::to_string(im) + "]",
           str(r_max) + " m is not a finger's moment arm (the bound is " + str(kMaxMomentArm) +
               " m); radii are in metres: are these millimetres?");
    if (r_max > 0.05)
      warn("the largest radius is " + str(r_max) + " m (" + str(r_max * 1000) +
           " mm); radii are in metres: are these millimetres?");
    if (r_max < 5e-4) warn("the largest radius is " + str(r_max * 1000) + " mm; radii are in metres");
    for (int j = 0; j < f.n(); ++j) {
      if (f.stiffness(j) > 20.0 || f.stiffness(j) < 1e-3)
        warn("stiffness[" + std::to_string(j) + "] = " + str(f.stiffness(j)) +
             " N·m/rad is far from a finger's (R2: 0.2 to 0.3 N·m/rad)");
      if (f.inertia(j) > 1e-2)
        warn("finger.inertia[" + std::to_string(j) + "] = " + str(f.inertia(j)) + " kg·m^2 is far above a finger's");
    }
    for (std::size_t i = 0; i < f.actuators.size(); ++i) {
      const double hold = tendon::sim::max_tension(f.actuators[i]);
      if (hold < f.f_max)
        warn("actuator " + std::to_string(i) + " holds at most " + str(hold) +
             " N (stall or current limit), below f_max = " + str(f.f_max) + " N");
    }
    if (f.f_max > 2000.0) warn("f_max = " + str(f.f_max) + " N is far above a finger tendon's");
    // Degrees, where a key says _deg: a range or a step under 2 "degrees"
    // is radians more likely than not.
    for (int j = 0; j < f.n(); ++j) {
      const std::string at = "[" + std::to_string(j) + "]";
      const double lo = f.q_min_deg(j), hi = f.q_max_deg(j);
      if (std::isfinite(lo) && std::isfinite(hi) && hi - lo < 2.0)
        warn("finger.q_min_deg" + at + " .. finger.q_max_deg" + at + " span " + str(hi - lo) +
             " deg; keys ending in _deg are in degrees: are these radians?");
      const double step = f.step_deg(j);
      if (step != 0.0 && std::abs(step) < 2.0 && f.step_deg.cwiseAbs().maxCoeff() < 2.0)
        warn("step_deg" + at + " = " + str(step) + " deg; keys ending in _deg are in degrees: are these radians?");
      if (std::isfinite(lo) && std::isfinite(hi) && (step < lo || step > hi))
        warn("step_deg" + at + " = " + str(step) + " deg is outside joint " + std::to_string(j) + "'s range [" +
             str(lo) + ", " + str(hi) + "] deg (finger.q_min_deg, finger.q_max_deg)");
    }
    if (!f.sensors.ideal && f.sensors.tension_full_scale < f.f_max)
      warn("sensors.tension_full_scale = " + str(f.sensors.tension_full_scale) + " N is below f_max = " + str(f.f_max) +
           " N: the load cells saturate before the tendons reach their limit");
  }

  // A key left out takes the default: noted, or refused for a file that must be complete.
  void use_default(const std::string& path) {
    if (complete_) fail(path, "missing (the built-in finger gives every key)");
    defaulted_.push_back(path);
  }

  std::string source_;
  FingerSpec none_;
  const FingerSpec* d_;
  bool complete_;
  std::vector<std::string> defaulted_;
};

FingerSpec parse_json(const std::string& text, const std::string& source, const FingerSpec* defaults) {
  json top;
  try {
    top = json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const json::parse_error& e) {
    std::string what = e.what();
    const auto close = what.find("] ");
    if (close != std::string::npos) what = what.substr(close + 2);
    throw Error(source + ": not valid JSON: " + what);
  }
  return Reader(source, defaults).read(top);
}

}  // namespace

ActuatorFacts actuator_facts(const FingerSpec& f) {
  ActuatorFacts a;
  const auto& m = f.actuators.front();
  static_cast<tendon::ActuatorModel<double>&>(a) = tendon::sim::actuator_model(m, f.tendon_stiffness(0));
  a.u_max = m.rated_voltage;
  a.stall_voltage = m.resistance * tendon::sim::transmission_ratio(m) / m.torque_constant;
  for (std::size_t i = 1; i < f.actuators.size(); ++i) {
    const double g = tendon::sim::dc_gain(f.actuators[i]);
    if (std::abs(g - a.dc_gain) > 1e-3 * a.dc_gain) a.identical = false;
    if (std::abs(f.tendon_stiffness(static_cast<Eigen::Index>(i)) - a.tendon_stiffness) > 1e-3 * a.tendon_stiffness)
      a.identical = false;
  }
  return a;
}

FloorFacts floor_facts(const FingerSpec& f, double f_min, double f_max) {
  const ActuatorFacts a = actuator_facts(f);
  FloorFacts ff;
  ff.motor_dc_gain = a.dc_gain;
  ff.stall_voltage = a.stall_voltage;
  // (15) needs f_max >= f_min max w / min w; the library's map gives w.
  ff.w_ratio = map_facts(map_source(f)).w_ratio;
  const double headroom = f_max / ff.w_ratio - f_min;
  ff.offset = std::max(0.0, std::min(3.0 * f.sensors.tension_noise, 0.9 * headroom));
  ff.torque_cost = ff.offset > 0.0 ? ff.offset * ff.w_ratio / (f_max - ff.w_ratio * f_min) : 0.0;
  return ff;
}

double tolerance_margin(const FingerSpec& f, double f_min, double f_max) {
  const FloorFacts ff = floor_facts(f, f_min, f_max);
  const ToleranceSpec& t = f.tolerances;
  const double target = f_min + ff.offset;
  const double m = (target * std::exp(t.sheath_friction) + t.load_cell_offset) / (1.0 - t.load_cell_gain) - target;
  const double headroom = f_max / ff.w_ratio - f_min;
  return std::max(0.0, std::min(m, 0.9 * headroom - ff.offset));
}

double integrator_torque(const FingerSpec& f, double f_min, double f_max) {
  constexpr double kMargin = 1.5;
  const MapFacts facts = map_facts(map_source(f));
  const Eigen::VectorXd w = facts.W.transpose();
  const Eigen::VectorXd f_rest = (f_min + floor_facts(f, f_min, f_max).offset) / w.minCoeff() * w;
  const Eigen::MatrixXd& R = f.R;
  const ToleranceSpec& t = f.tolerances;
  const Eigen::VectorXd per_tendon =
      ((t.moment_arm + t.load_cell_gain) * f_rest.array().abs() + t.load_cell_offset).matrix();
  return kMargin * (R.cwiseAbs() * per_tendon).maxCoeff();
}

DesignInput design_input(const FingerSpec& f, double rate_hz) {
  const ActuatorFacts a = actuator_facts(f);
  DesignInput in;
  in.R = f.R;
  in.stiffness = f.stiffness;
  in.actuator = a;
  in.sample_rate = rate_hz;
  in.integrator_torque = integrator_torque(f, f.f_min, f.f_max);
  if (f.gains.given && !f.gains.explicit_gains) {
    in.joint_poles = f.gains.joint_poles;
    in.internal_pole = f.gains.internal_pole;
    in.kd = f.gains.kd;
  } else {
    in.joint_poles = Eigen::VectorXd::Constant(f.n(), 4.0);
  }
  if (f.pose_dependent()) {
    // The grid tune reports the closed loops over: 9 angles per joint up to
    // three joints, 5 for four, 3 beyond.
    const int n = f.n();
    const int g = n <= 3 ? 9 : (n == 4 ? 5 : 3);
    long long total = 1;
    for (int j = 0; j < n; ++j) total *= g;
    for (long long k = 0; k < total; ++k) {
      Eigen::VectorXd q(n);
      long long rest = k;
      for (int j = 0; j < n; ++j) {
        const double t = static_cast<double>(rest % g) / (g - 1);
        rest /= g;
        q(j) = (f.q_min_deg(j) + t * (f.q_max_deg(j) - f.q_min_deg(j))) * M_PI / 180.0;
      }
      in.R_range.push_back(f.R_at(q));
      in.range_poses.push_back(q);
    }
  }
  return in;
}

MapSource map_source(const FingerSpec& f) {
  MapSource src;
  src.name = f.source;
  for (int i = 0; i < f.n(); ++i) {
    std::vector<double> row;
    for (int k = 0; k < f.n() + 1; ++k) row.push_back(f.R(i, k));
    src.rows.push_back(row);
    src.lines.push_back(0);
  }
  return src;
}

const FingerSpec& builtin_finger() {
  static const FingerSpec f = [] {
    FingerSpec s = parse_json(kR2IndexFingerJson, "built-in r2-index", nullptr);
    s.source = "built-in r2-index";
    return s;
  }();
  return f;
}

FingerSpec parse_finger(const std::string& text, const std::string& source, const FingerSpec* defaults) {
  return parse_json(text, source, defaults ? defaults : &builtin_finger());
}

bool is_finger_file(const std::string& name_or_path) {
  const std::vector<std::string> presets = finger_names();
  return std::find(presets.begin(), presets.end(), name_or_path) == presets.end();
}

FingerSpec load_finger(const std::string& name_or_path) {
  if (name_or_path.empty() || name_or_path == "r2-index") return builtin_finger();
  std::ifstream in(name_or_path);
  if (!in)
    throw Error(name_or_path +
                ": cannot open the finger file (--finger takes r2-index or the path of a finger "
                "file; tendon-sim finger --template N writes one)");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_finger(ss.str(), name_or_path, nullptr);
}

std::string describe_defaults(const FingerSpec& f) {
  if (f.defaulted.empty()) return "";
  return f.source + ": took the R2 index finger's values for: " + join(f.defaulted, ", ");
}

MapSource load_map_option(const std::string& finger, const std::string& csv_file) {
  if (!csv_file.empty() || finger.empty() || !is_finger_file(finger)) return load_map(finger, csv_file);
  const FingerSpec f = load_finger(finger);
  for (const std::string& w : f.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return map_source(f);
}

std::string finger_template(int n, bool pose_dependent) {
  if (n < 1 || n > kMaxJoints)
    throw Error("--template: a finger has 1 to " + std::to_string(kMaxJoints) + " joints, got " + std::to_string(n));
  // n flexors, one per joint, and one extensor across every joint: W is
  // uniform, so (15) holds for any f_max > f_min, and R R^T = diag(r) (I +
  // 1 1^T) diag(r) is well conditioned for every n. K_j = k_t r_j^2 / 4 puts
  // each joint's torque loop (33) 4 to 4 (n + 1) times faster than its
  // position loop (35): tune's checks hold at 4 rad/s for n up to 6.
  std::ostringstream os;
  auto list = [&](const std::function<double(int)>& v, int size, int precision) {
    std::ostringstream l;
    l.precision(precision);
    l << "[";
    for (int i = 0; i < size; ++i) l << (i ? ", " : "") << v(i);
    l << "]";
    return l.str();
  };
  auto radius = [](int j) { return 0.006 - 0.0005 * j; };
  constexpr double kTendonStiffness = 7.0e4;  // [N/m]
  os << "// A finger file for tendon-sim: " << n << " joint" << (n > 1 ? "s" : "") << ", " << n + 1
     << " tendons. SI units; angles in degrees where a key says _deg.\n"
        "// Required: R, f_min, f_max, stiffness. Every other key may be left out: it then takes\n"
        "// the value of the built-in R2 index finger (fingers/r2-index.json), and the program\n"
        "// says which keys it took. Check it with: tendon-sim finger FILE; tune with: tendon-sim tune --finger FILE\n"
        "{\n"
        "  \"name\": \"my-finger-"
     << n << "\",\n  \"joints\": [";
  for (int j = 0; j < n; ++j) os << (j ? ", " : "") << "\"j" << j << "\"";
  os << "],\n"
        "  // Tendon map R of (1): one row per joint, one column per tendon, signed pulley\n"
        "  // radii in metres (positive: pulling the tendon turns the joint positively).\n"
        "  // Here: tendon j flexes joint j, the last tendon extends every joint.\n";
  if (pose_dependent)
    os << "  // The arms change with the pose: an entry [a, b, c] is a + b q + c q^2 m, q the\n"
          "  // joint's angle in radians. Here each flexor's arm grows by 15% per radian of\n"
          "  // flexion and the extensor's shrinks by 10%.\n";
  os << "  \"R\": [\n";
  for (int j = 0; j < n; ++j) {
    os << "    [";
    for (int i = 0; i < n + 1; ++i) {
      const double r = i == j ? radius(j) : (i == n ? -radius(j) : 0.0);
      char buf[64];
      if (pose_dependent && r != 0.0)
        std::snprintf(buf, sizeof buf, "%s[%.4f, %.6f]", i ? ", " : "", r, (r > 0.0 ? 0.15 : 0.1) * std::abs(r));
      else
        std::snprintf(buf, sizeof buf, "%s%.4f", i ? ", " : "", r);
      os << buf;
    }
    os << "]" << (j + 1 < n ? "," : "") << "\n";
  }
  os << "  ],\n"
        "  \"f_min\": 5.0,    // lowest tension every tendon keeps [N]\n"
        "  \"f_max\": 120.0,  // highest tension [N]\n"
        "  // Joint stiffness of the stiffness law (22), the diagonal of K [N·m/rad]; here\n"
        "  // k_t r_j^2 / 4, which keeps every joint's torque loop well above its position loop.\n"
        "  \"stiffness\": "
     << list([&](int j) { return kTendonStiffness * radius(j) * radius(j) / 4.0; }, n, 3)
     << ",\n"
        "  // Target of the step experiment, one angle per joint [deg].\n"
        "  \"step_deg\": "
     << list([&](int j) { return j % 2 == 0 ? 30.0 : 45.0; }, n, 3)
     << ",\n"
        "  // The torque ramp of section 8.3 (tendon-sim torque-ramp): left out, it ramps the\n"
        "  // joint with the largest surface normal to 4/3 of where the tension distribution\n"
        "  // begins to scale, with the tensions in [f_min, f_max].\n"
        "  // \"torque_ramp\": {\"joint\": \"j0\", \"peak\": 0.2, \"f_min\": 5.0, \"f_max\": 120.0},\n"
        "  // The actuator of every tendon (or a list of N+1 objects, one per tendon).\n"
        "  \"actuators\": {\"rated_voltage\": 24.0, \"current_limit\": 0.7},\n"
        "  \"tendons\": {\"stiffness\": 7.0e4, \"damping\": 50.0},  // [N/m], [N·s/m]\n"
        "  \"finger\": {\n"
        "    \"inertia\": "
     << list([](int) { return 1.0e-4; }, n, 3)
     << ",  // [kg·m^2]\n"
        "    \"damping\": "
     << list([](int) { return 3.0e-3; }, n, 3)
     << ",  // [N·m·s/rad]\n"
        "    \"q_min_deg\": "
     << list([](int) { return -15.0; }, n, 3) << ",\n    \"q_max_deg\": " << list([](int) { return 100.0; }, n, 3)
     << "\n    // The serial chain of --plant mujoco-serial (left out: 25 g, 45 mm links about y):\n"
        "    // \"link_mass\": [...] [kg], \"link_length\": [...] [m], \"link_axis\": [\"y\", ...]\n"
        "  },\n"
        "  // How far the built finger may be from this file, each +-: what the stiffness\n"
        "  // integrator (--integrator) is sized for and a campaign draws its errors from.\n"
        "  // \"tolerances\": {\"moment_arm\": 0.05, \"tendon_stiffness\": 0.2, \"dc_gain\": 0.2,\n"
        "  //                 \"load_cell_gain\": 0.03, \"load_cell_offset\": 0.3, \"sheath_friction\": 0.3},\n"
        "  // Gains: design targets (every joint's pole of (35), or joint_poles per joint)\n"
        "  // or explicit gains {\"joint\": {\"kp\": [...], \"kp_internal\": ..., \"kd\": ...},\n"
        "  // \"tendon\": {\"kp\": ..., \"kd\": ...}}.\n"
        "  \"gains\": {\"pole\": 4.0}\n"
        "}\n";
  return os.str();
}

}  // namespace tendon::experiments

namespace tendon::experiments {

void require_constant_arms(const FingerSpec& f, const std::string& what) {
  if (f.pose_dependent())
    throw Error(f.source + ": " + what +
                " runs constant moment arms, and this finger's change with the pose (step, hand, torque-ramp, faults, "
                "campaign and pil follow them; "
                "docs/your-finger.md, section 7)");
}

Eigen::MatrixXd FingerSpec::R_at(const Eigen::VectorXd& q) const {
  // R + q (C_1 + q (C_2 + q C_3)), row j by q_j.
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(R.rows(), R.cols());
  for (std::size_t k = R_terms.size(); k >= 1; --k) r = q.asDiagonal() * (r + R_terms[k - 1]);
  return r + R;
}

}  // namespace tendon::experiments
