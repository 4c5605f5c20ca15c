#pragma once
/// \file
/// MuJoCo as a second physics engine for the simulated plant (host only;
/// the optional target tendon::mujoco, MuJoCo 2.2.2 as Debian packages it).
///
/// A tendon::sim::Plant whose PlantConfig::engine is one of the factories
/// below keeps its sensors, faults, brakes and counters, and MuJoCo
/// integrates the motion. The MJCF is generated from the plant's
/// configuration, in two forms:
///  - the twin (twin_mjcf): one hinge per joint on its own body, with the
///    native plant's constant joint inertia and damping;
///  - the serial chain (serial_mjcf): links with mass and length, each
///    hinged on the one before, whose inertia matrix depends on the
///    configuration.
/// Each actuator is a slider of the actuator's reflected inertia J / rho^2
/// with the viscous friction b / rho^2 as its damping, driven by a general
/// actuator whose control is the voltage: force = Kt / (R rho) u - Kt Ke /
/// (R rho^2) xdot, the motor with its inductance left out (the current
/// follows the voltage at once), the current limit as the force range.
///
/// Pull-only elastic tendons. MuJoCo 2.2.2's tendon spring pushes as well as
/// pulls. The tendons here are fixed tendons of length x_i - (R^T q)_i with
/// MuJoCo's spring and damper off; their tension, the native law
/// f = max(0, k s + c ds/dt) while s > 0 and 0 when slack, is applied as a
/// passive force through the tendon's coefficients (mjcb_passive), as are
/// the native plant's joint limits and surface for the generated models.
/// The callback is global to the process: it acts on the models registered
/// by this header's engines and hands every other model to the callback
/// that was installed before it.
///
/// A user's model (--mjcf) may route its tendons as spatial tendons, over
/// sites and wrapping geoms from the motor slider's site through the
/// finger: MuJoCo computes their length and its Jacobian (ten_length,
/// ten_J) every step, so their moment arms change with the pose as the
/// geometry makes them. The same pull-only law acts on their stretch,
/// ten_length minus the spring length, through ten_J.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "tendon/sim/plant.hpp"

namespace tendon::mujoco {

/// A link of the serial chain: the joint at its base turns it.
struct Link {
  double mass = 0.01;    ///< [kg]
  double length = 0.03;  ///< [m], along the link's x axis
  char axis = 'y';       ///< the hinge's axis in the link's frame: 'x', 'y' or 'z'
};

/// How MuJoCo integrates.
struct Options {
  double timestep = 1.0e-3;  ///< the longest MuJoCo step [s]; a plant step is split into equal ones
  /// The longest step while a joint limit or the surface of a generated
  /// model is engaged or within reach of this plant step [s]: their
  /// springs make modes of 1,100 (R2's surface) to 3,200 rad/s (R2's medial
  /// limit), beyond RK4's stability at 1 ms; at 0.1 ms a finger that hits
  /// its limit at 250 deg/s agrees with the native plant within 0.004 deg.
  double contact_timestep = 0.1e-3;
  int integrator = mjINT_RK4;  ///< mjtIntegrator
};

/// A model that cannot be bound or loaded: one line naming the file, the
/// element and the problem.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {

inline std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// What the passive callback applies to one registered model (indices into
/// qpos and qvel).
struct Law {
  struct Term {
    int qpos = 0, dof = 0;
    double coef = 0.0;
    bool motor = false;  // the motor slider's term (the sheath's side)
  };
  struct Tendon {
    std::vector<Term> terms;  // a fixed tendon's coefficients
    double stiffness = 0.0, damping = 0.0, rest = 0.0;
    double sheath = 0.0;  // mu theta
    int motor_dof = -1;
    int spatial = -1;  // a spatial tendon's id: its length and Jacobian are MuJoCo's (rest: its spring length)
  };
  struct Limit {
    int qpos = 0, dof = 0;
    double q_min = 0, q_max = 0, stiffness = 0, damping = 0, normal = 0;
    // The taut tendons' stiffness and damping, with the joint's, on this
    // joint: the diagonal of R K R^T and of R C R^T + B [N*m/rad], [N*m*s/rad].
    double tendon_stiffness = 0, tendon_damping = 0;
  };
  std::vector<Tendon> tendons;
  std::vector<Limit> joints;  // the native joint limits and surface (generated models)

  // The fastest mechanical mode at d, by the joints' diagonal: the largest
  // D_jj / M_jj + sqrt(K_jj / M_jj), M the mass matrix at the pose (a serial
  // chain's changes with it) [rad/s]; 0 without joints.
  double mode_bound(const mjModel* m, const mjData* d) const noexcept {
    double lambda = 0.0;
    for (const Limit& l : joints) {
      const double mass = d->qM[m->dof_Madr[l.dof]];
      if (!(mass > 0.0)) continue;
      lambda = std::max(lambda, l.tendon_damping / mass + std::sqrt(l.tendon_stiffness / mass));
    }
    return lambda;
  }

  // True when a limit or the surface is engaged at d or could be within dt
  // (the speed of the joints over dt, and 1 mrad or 0.1 mm more).
  bool contact_near(const mjData* d, double dt) const noexcept {
    double p = -surface_offset, reach = 1e-4;
    for (const Limit& l : joints) {
      const double q = d->qpos[l.qpos], qd = d->qvel[l.dof];
      const double margin = std::abs(qd) * dt + 1e-3;
      if (q < l.q_min + margin || q > l.q_max - margin) return true;
      p += l.normal * q;
      reach += std::abs(l.normal * qd) * dt;
    }
    return surface && p > -reach;
  }
  bool surface = false;
  double surface_offset = 0, surface_stiffness = 0, surface_damping = 0;
  double stick_velocity = 2.0e-5;

  // The stretch of tendon t at d and its rate: a spatial tendon's from
  // MuJoCo's length and Jacobian (mj_fwdPosition has run; the rate is
  // ten_J qvel, which mj_fwdVelocity has not yet formed when a caller
  // outside the step asks).
  void stretch(const mjModel* m, const Tendon& t, const mjData* d, double& s, double& sd) const noexcept {
    s = -t.rest;
    sd = 0.0;
    if (t.spatial >= 0) {
      s += d->ten_length[t.spatial];
      for_each_dof(m, d, t.spatial, [&](int dof, double jac) { sd += jac * d->qvel[dof]; });
      return;
    }
    for (const Term& e : t.terms) {
      s += e.coef * d->qpos[e.qpos];
      sd += e.coef * d->qvel[e.dof];
    }
  }
  // Calls fn(dof, dL/dqvel_dof) for each entry of spatial tendon `id`'s row
  // of ten_J (dense or sparse as the model's Jacobian is).
  template <class Fn>
  static void for_each_dof(const mjModel* m, const mjData* d, int id, Fn&& fn) noexcept {
    const bool sparse = m->opt.jacobian == mjJAC_SPARSE || (m->opt.jacobian == mjJAC_AUTO && m->nv >= 60);
    if (sparse) {
      const int adr = d->ten_J_rowadr[id];
      for (int k = 0; k < d->ten_J_rownnz[id]; ++k) fn(d->ten_J_colind[adr + k], d->ten_J[adr + k]);
    } else {
      for (int v = 0; v < m->nv; ++v) {
        const double jac =
            d->ten_J[static_cast<std::size_t>(id) * static_cast<std::size_t>(m->nv) + static_cast<std::size_t>(v)];
        if (jac != 0.0) fn(v, jac);
      }
    }
  }

  // Tension of tendon t (the finger's side) at d.
  double tension(const mjModel* m, const Tendon& t, const mjData* d) const noexcept {
    double s = 0.0, sd = 0.0;
    stretch(m, t, d, s, sd);
    if (!(s > 0.0)) return 0.0;
    const double f = t.stiffness * s + t.damping * sd;
    return f > 0.0 ? f : 0.0;
  }
  double sheath_factor(const Tendon& t, const mjData* d) const noexcept {
    if (!(t.sheath > 0.0) || t.motor_dof < 0) return 1.0;
    double sigma = d->qvel[t.motor_dof] / stick_velocity;
    sigma = sigma > 1.0 ? 1.0 : (sigma < -1.0 ? -1.0 : sigma);
    return std::exp(t.sheath * sigma);
  }

  void apply(const mjModel* m, const mjData* dc, mjtNum* qfrc) const noexcept {
    for (const Tendon& t : tendons) {
      const double f = tension(m, t, dc);
      if (f == 0.0) continue;
      const double on_motor = f * sheath_factor(t, dc);
      if (t.spatial >= 0) {
        for_each_dof(m, dc, t.spatial,
                     [&](int dof, double jac) { qfrc[dof] -= jac * (dof == t.motor_dof ? on_motor : f); });
        continue;
      }
      for (const Term& e : t.terms) qfrc[e.dof] -= e.coef * (e.motor ? on_motor : f);
    }
    double p = -surface_offset, pd = 0.0;
    for (const Limit& l : joints) {
      const double q = dc->qpos[l.qpos], qd = dc->qvel[l.dof];
      if (q < l.q_min) {
        const double push = l.stiffness * (l.q_min - q) - l.damping * qd;
        if (push > 0.0) qfrc[l.dof] += push;
      } else if (q > l.q_max) {
        const double push = l.stiffness * (q - l.q_max) + l.damping * qd;
        if (push > 0.0) qfrc[l.dof] -= push;
      }
      p += l.normal * q;
      pd += l.normal * qd;
    }
    if (surface && p > 0.0) {
      const double lambda = surface_stiffness * p + surface_damping * pd;
      if (lambda > 0.0)
        for (const Limit& l : joints) qfrc[l.dof] -= l.normal * lambda;
    }
  }
};

/// The models the callback acts on.
class Registry {
 public:
  static Registry& instance() {
    static Registry r;
    return r;
  }
  void add(const mjModel* m, const Law* law) {
    std::lock_guard<std::mutex> lock(mutex_);
    // Installed at the first engine, and again if someone replaced it since
    // (theirs is then the one handed the other models).
    if (mjcb_passive != &Registry::callback) {
      previous_ = mjcb_passive;
      mjcb_passive = &Registry::callback;
    }
    // MuJoCo prints its warnings (an unstable step, which also resets the
    // state) on stdout; they go to stderr, so that a JSON report on stdout
    // stays JSON. A handler installed by the program stays.
    if (!mju_user_warning) mju_user_warning = &Registry::warning;
    entries_.emplace_back(m, law);
  }
  void remove(const mjModel* m) noexcept {
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = 0; i < entries_.size(); ++i)
      if (entries_[i].first == m) {
        entries_[i] = entries_.back();
        entries_.pop_back();
        return;
      }
  }
  const Law* find(const mjModel* m) noexcept {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& e : entries_)
      if (e.first == m) return e.second;
    return nullptr;
  }

 private:
  static void warning(const char* msg) { std::fprintf(stderr, "tendon::mujoco: MuJoCo warning: %s\n", msg); }
  static void callback(const mjModel* m, mjData* d) {
    Registry& r = instance();
    const Law* law = r.find(m);
    if (law) {
      law->apply(m, d, d->qfrc_passive);
    } else if (r.previous_) {
      r.previous_(m, d);
    }
  }
  std::mutex mutex_;
  std::vector<std::pair<const mjModel*, const Law*>> entries_;
  mjfGeneric previous_ = nullptr;
};

/// MuJoCo's error text on one line.
inline std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

inline mjModel* load_xml_text(const std::string& xml, const std::string& name) {
  auto vfs = std::make_unique<mjVFS>();  // 2 MB of file table: not on the stack
  mj_defaultVFS(vfs.get());
  const std::string file = name + ".xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(), static_cast<int>(xml.size())) != 0)
    throw ModelError(name + ": cannot hold the generated MJCF in MuJoCo's file system");
  std::copy(xml.begin(), xml.end(), static_cast<char*>(vfs->filedata[vfs->nfile - 1]));
  char error[1000] = "";
  mjModel* m = mj_loadXML(file.c_str(), vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) throw ModelError(name + ": MuJoCo refused the generated MJCF: " + one_line(error));
  return m;
}

}  // namespace detail

namespace detail {

/// A generated model: `finger`, the finger's bodies with hinges q0..,
/// beside the motor sliders m0.., their actuators a0.. and the fixed
/// tendons t0.. (joint j, motor and tendon i); no gravity.
template <int N>
std::string generated_mjcf(const std::string& name, const tendon::sim::PlantConfig<N>& c, const Options& o,
                           const std::string& finger) {
  std::ostringstream bodies, actuators, tendons;
  for (int i = 0; i < N + 1; ++i) {
    const tendon::sim::MotorParams& p = c.motors[static_cast<std::size_t>(i)];
    const double rho = tendon::sim::transmission_ratio(p);
    const double gain = p.torque_constant / (p.resistance * rho);
    const double emf = p.torque_constant * p.back_emf_constant / (p.resistance * rho * rho);
    bodies << "    <body name=\"motor" << i << "\" pos=\"0 " << num(0.05 * (i + 1)) << " -0.2\">\n"
           << "      <joint name=\"m" << i << "\" type=\"slide\" axis=\"1 0 0\" damping=\""
           << num(p.viscous_friction / (rho * rho)) << "\"/>\n"
           << "      <inertial pos=\"0 0 0\" mass=\"" << num(tendon::sim::reflected_mass(p))
           << "\" diaginertia=\"1e-6 1e-6 1e-6\"/>\n    </body>\n";
    actuators << "    <general name=\"a" << i << "\" joint=\"m" << i << "\" gainprm=\"" << num(gain)
              << "\" biastype=\"affine\" biasprm=\"0 0 " << num(-emf) << "\" ctrllimited=\"true\" ctrlrange=\""
              << num(-p.rated_voltage) << " " << num(p.rated_voltage) << "\"";
    if (std::isfinite(p.current_limit)) {
      const double fmax = p.torque_constant * p.current_limit / rho;
      actuators << " forcelimited=\"true\" forcerange=\"" << num(-fmax) << " " << num(fmax) << "\"";
    }
    actuators << "/>\n";
    tendons << "    <fixed name=\"t" << i << "\">\n      <joint joint=\"m" << i << "\" coef=\"1\"/>\n";
    for (int j = 0; j < N; ++j)
      if (c.R(j, i) != 0.0) tendons << "      <joint joint=\"q" << j << "\" coef=\"" << num(-c.R(j, i)) << "\"/>\n";
    tendons << "    </fixed>\n";
  }
  const char* integrator = o.integrator == mjINT_RK4 ? "RK4" : o.integrator == mjINT_IMPLICIT ? "implicit" : "Euler";
  return "<mujoco model=\"" + name + "\">\n  <option timestep=\"" + num(o.timestep) + "\" integrator=\"" + integrator +
         "\" gravity=\"0 0 0\"/>\n  <worldbody>\n" + bodies.str() + finger + "  </worldbody>\n  <tendon>\n" +
         tendons.str() + "  </tendon>\n  <actuator>\n" + actuators.str() + "  </actuator>\n</mujoco>\n";
}

}  // namespace detail

/// The twin: each joint a hinge on its own body, the body's inertia about
/// the hinge the native plant's joint inertia, the joint's damping the
/// native one; no gravity, no contacts (no geoms).
template <int N>
std::string twin_mjcf(const tendon::sim::PlantConfig<N>& c, const Options& o = {}) {
  using detail::num;
  std::ostringstream finger;
  for (int j = 0; j < N; ++j) {
    const std::string J = num(c.joint_inertia(j));
    finger << "    <body name=\"joint" << j << "\" pos=\"0 0 " << num(0.05 * j) << "\">\n"
           << "      <joint name=\"q" << j << "\" type=\"hinge\" axis=\"0 1 0\" damping=\"" << num(c.joint_damping(j))
           << "\"/>\n      <inertial pos=\"0 0 0\" mass=\"0.001\" diaginertia=\"" << J << " " << J << " " << J
           << "\"/>\n    </body>\n";
  }
  return detail::generated_mjcf("twin", c, o, finger.str());
}

/// The radius of the serial chain's links [m]: a finger about 16 mm thick.
inline constexpr double kLinkRadius = 0.008;

/// The serial chain: link j (links[j]) hinged at the end of link j - 1 about
/// its axis, a solid cylinder of its mass and length along x and of radius
/// kLinkRadius, the joints' damping the native ones; no gravity, no
/// contacts.
template <int N>
std::string serial_mjcf(const tendon::sim::PlantConfig<N>& c, const std::vector<Link>& links, const Options& o = {}) {
  using detail::num;
  if (links.size() != static_cast<std::size_t>(N))
    throw ModelError("serial chain: " + std::to_string(links.size()) + " links for " + std::to_string(N) + " joints");
  std::string finger, close;
  double offset = 0.0;
  for (int j = 0; j < N; ++j) {
    const Link& l = links[static_cast<std::size_t>(j)];
    const std::string axis = l.axis == 'x' ? "1 0 0" : l.axis == 'z' ? "0 0 1" : "0 1 0";
    // A solid cylinder of the finger's thickness (kLinkRadius): a finger
    // pointing along a hinge's axis keeps an inertia about it.
    const double m = l.mass, len = l.length, r = kLinkRadius;
    const double across = m * (3.0 * r * r + len * len) / 12.0, along = m * r * r / 2.0;
    std::string pad(static_cast<std::size_t>(4 + 2 * j), ' ');
    finger += pad + "<body name=\"link" + std::to_string(j) + "\" pos=\"" + num(offset) + " 0 0\">\n" + pad +
              "  <joint name=\"q" + std::to_string(j) + "\" type=\"hinge\" axis=\"" + axis + "\" damping=\"" +
              num(c.joint_damping(j)) + "\"/>\n" + pad + "  <inertial pos=\"" + num(len / 2) + " 0 0\" mass=\"" +
              num(m) + "\" diaginertia=\"" + num(along) + " " + num(across) + " " + num(across) + "\"/>\n";
    close = pad + "</body>\n" + close;
    offset = len;
  }
  return detail::generated_mjcf("serial", c, o, finger + close);
}

/// A loaded MuJoCo model with its state, bound to a plant of N joints: its
/// finger hinges, motor sliders, the actuators on them and its fixed
/// tendons, in order, and what the passive callback applies to it.
template <int N>
class Engine final : public tendon::sim::PlantEngine<N> {
 public:
  using Base = tendon::sim::PlantEngine<N>;
  using typename Base::HoldMask;
  using typename Base::JointVector;
  using typename Base::Motion;
  using typename Base::TendonVector;

  /// Where a plant's quantities are in the model.
  struct Binding {
    std::array<int, static_cast<std::size_t>(N)> joint_qpos{}, joint_dof{};
    std::array<int, static_cast<std::size_t>(N) + 1> motor_qpos{}, motor_dof{}, actuator{};
    /// The motor current per unit of force on the slider, rho / K_t [A/N].
    std::array<double, static_cast<std::size_t>(N) + 1> current_per_force{};
  };

  /// Takes ownership of `model` (deleted with the engine).
  Engine(mjModel* model, const Binding& b, const detail::Law& law, const Options& o)
      : model_(model), binding_(b), law_(law), options_(o) {
    if (!model_) throw ModelError("no model");
    // The actuators' force as MuJoCo computes it (its own space, gear g):
    // gainprm u + biasprm[2] g xdot, clamped to forcerange; g times it on
    // the slider.
    for (std::size_t k = 0; k < static_cast<std::size_t>(N) + 1; ++k) {
      const int a = binding_.actuator[k];
      const double gear = model_->actuator_gear[6 * a];
      gain_[k] = model_->actuator_gainprm[a * mjNGAIN];
      velocity_[k] =
          model_->actuator_biastype[a] == mjBIAS_AFFINE ? model_->actuator_biasprm[a * mjNBIAS + 2] * gear : 0.0;
      force_min_[k] = model_->actuator_forcelimited[a] ? model_->actuator_forcerange[2 * a] : -HUGE_VAL;
      force_max_[k] = model_->actuator_forcelimited[a] ? model_->actuator_forcerange[2 * a + 1] : HUGE_VAL;
      current_per_force_[k] = binding_.current_per_force[k] * gear;
    }
    data_ = mj_makeData(model_);
    if (!data_) {
      mj_deleteModel(model_);
      throw ModelError("MuJoCo could not allocate the model's data");
    }
    detail::Registry::instance().add(model_, &law_);
  }
  Engine(const Engine& o)
      : Base(o),
        model_(mj_copyModel(nullptr, o.model_)),
        binding_(o.binding_),
        law_(o.law_),
        options_(o.options_),
        gain_(o.gain_),
        velocity_(o.velocity_),
        force_min_(o.force_min_),
        force_max_(o.force_max_),
        current_per_force_(o.current_per_force_),
        held_at_(o.held_at_),
        was_held_(o.was_held_) {
    data_ = model_ ? mj_makeData(model_) : nullptr;
    if (!data_) {
      if (model_) mj_deleteModel(model_);
      throw ModelError("MuJoCo could not copy the model");
    }
    mj_copyData(data_, model_, o.data_);
    stretch_ = o.stretch_;
    rate_ = o.rate_;
    arms_ = o.arms_;
    detail::Registry::instance().add(model_, &law_);
  }
  Engine& operator=(const Engine&) = delete;
  ~Engine() override {
    detail::Registry::instance().remove(model_);
    mj_deleteData(data_);
    mj_deleteModel(model_);
  }

  std::unique_ptr<Base> clone() const override { return std::make_unique<Engine>(*this); }

  void reset() noexcept override {
    mj_resetData(model_, data_);
    held_at_.fill(0.0);
    was_held_.fill(false);
  }

  void set(const Motion& s) noexcept override {
    for (int i = 0; i < N + 1; ++i) {
      data_->qpos[motor_qpos(i)] = s.x(i);
      data_->qvel[motor_dof(i)] = s.xdot(i);
      // A held actuator put somewhere else is held there.
      if (was_held_[static_cast<std::size_t>(i)]) held_at_[static_cast<std::size_t>(i)] = s.x(i);
    }
    for (int j = 0; j < N; ++j) {
      data_->qpos[joint_qpos(j)] = s.q(j);
      data_->qvel[joint_dof(j)] = s.qdot(j);
    }
    mj_forward(model_, data_);
    record_geometry();
  }

  void step(const TendonVector& u, const JointVector& tau_e, const HoldMask& held, double dt,
            Motion& out) noexcept override {
    for (int i = 0; i < N + 1; ++i) {
      const auto k = static_cast<std::size_t>(i);
      data_->ctrl[binding_.actuator[k]] = u(i);
      if (held[k] && !was_held_[k]) held_at_[k] = data_->qpos[motor_qpos(i)];
      was_held_[k] = held[k];
    }
    for (int j = 0; j < N; ++j) data_->qfrc_applied[joint_dof(j)] = tau_e(j);
    // RK4 stays accurate for h |lambda| <= 1 (plant.hpp's rule): the step
    // shrinks where the chain's pose leaves a joint little inertia, and
    // near a limit or the surface.
    double h =
        law_.contact_near(data_, dt) ? std::min(options_.timestep, options_.contact_timestep) : options_.timestep;
    const double lambda = law_.mode_bound(model_, data_);
    if (lambda * h > 1.0) h = 1.0 / lambda;
    double count = std::ceil(dt / h * (1.0 - 1e-12));
    if (count < 1.0) count = 1.0;
    if (count > 1.0e7) count = 1.0e7;
    const auto n = static_cast<long>(count);
    model_->opt.timestep = dt / static_cast<double>(n);
    for (long s = 0; s < n; ++s) {
      mj_step(model_, data_);
      // A brake: the held slider back where it was held, at rest.
      for (int i = 0; i < N + 1; ++i)
        if (held[static_cast<std::size_t>(i)]) {
          data_->qpos[motor_qpos(i)] = held_at_[static_cast<std::size_t>(i)];
          data_->qvel[motor_dof(i)] = 0.0;
        }
    }
    for (int i = 0; i < N + 1; ++i) {
      const auto k = static_cast<std::size_t>(i);
      out.x(i) = data_->qpos[motor_qpos(i)];
      out.xdot(i) = data_->qvel[motor_dof(i)];
      // The actuator's force at the state reached, as MuJoCo computes it.
      double f = gain_[k] * u(i) + velocity_[k] * out.xdot(i);
      f = f > force_max_[k] ? force_max_[k] : (f < force_min_[k] ? force_min_[k] : f);
      out.current(i) = f * current_per_force_[k];
    }
    for (int j = 0; j < N; ++j) {
      out.q(j) = data_->qpos[joint_qpos(j)];
      out.qdot(j) = data_->qvel[joint_dof(j)];
    }
    if (spatial_) {
      // The tendons' length and Jacobian at the state reached (mj_step
      // leaves those of the state it started from).
      mj_kinematics(model_, data_);
      mj_comPos(model_, data_);
      mj_tendon(model_, data_);
      record_geometry();
    }
  }

  /// With a spatial tendon, every tendon's stretch and the moment arms
  /// -dL_i/dq_j as MuJoCo computes them (PlantEngine::geometry).
  bool geometry(TendonVector& stretch, TendonVector& rate,
                Eigen::Matrix<double, N, N + 1>& arms) const noexcept override {
    if (!spatial_) return false;
    stretch = stretch_;
    rate = rate_;
    arms = arms_;
    return true;
  }

  const mjModel* model() const noexcept { return model_; }
  mjData* data() const noexcept { return data_; }
  const Binding& binding() const noexcept { return binding_; }

 private:
  int motor_qpos(int i) const noexcept { return binding_.motor_qpos[static_cast<std::size_t>(i)]; }
  int motor_dof(int i) const noexcept { return binding_.motor_dof[static_cast<std::size_t>(i)]; }
  int joint_qpos(int j) const noexcept { return binding_.joint_qpos[static_cast<std::size_t>(j)]; }
  int joint_dof(int j) const noexcept { return binding_.joint_dof[static_cast<std::size_t>(j)]; }

  // The tendons' stretch and moment arms at data_'s state, when a tendon
  // is spatial.
  void record_geometry() noexcept {
    if (!spatial_) return;
    for (int i = 0; i < N + 1; ++i) {
      const detail::Law::Tendon& t = law_.tendons[static_cast<std::size_t>(i)];
      law_.stretch(model_, t, data_, stretch_(i), rate_(i));
      for (int j = 0; j < N; ++j) arms_(j, i) = 0.0;
      auto add = [&](int dof, double jac) {
        for (int j = 0; j < N; ++j)
          if (dof == joint_dof(j)) arms_(j, i) -= jac;
      };
      if (t.spatial >= 0) {
        detail::Law::for_each_dof(model_, data_, t.spatial, add);
      } else {
        for (const detail::Law::Term& e : t.terms) add(e.dof, e.coef);
      }
    }
  }
  static bool any_spatial(const detail::Law& law) noexcept {
    for (const detail::Law::Tendon& t : law.tendons)
      if (t.spatial >= 0) return true;
    return false;
  }

  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  Binding binding_;
  detail::Law law_;
  bool spatial_ = any_spatial(law_);
  TendonVector stretch_ = TendonVector::Zero(), rate_ = TendonVector::Zero();
  Eigen::Matrix<double, N, N + 1> arms_ = Eigen::Matrix<double, N, N + 1>::Zero();
  Options options_;
  std::array<double, static_cast<std::size_t>(N) + 1> gain_{}, velocity_{}, force_min_{}, force_max_{};
  std::array<double, static_cast<std::size_t>(N) + 1> current_per_force_{};  // per force in the actuator's space
  std::array<double, static_cast<std::size_t>(N) + 1> held_at_{};
  std::array<bool, static_cast<std::size_t>(N) + 1> was_held_{};
};

namespace detail {

inline int id_of(const mjModel* m, int type, const std::string& name, const std::string& file, const char* what) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw ModelError(file + ": " + what + " '" + name + "': no such element in the model");
  return id;
}

}  // namespace detail

/// The engine of a generated model (twin_mjcf or serial_mjcf of c): the
/// native plant's tendons, joint limits, surface and sheath friction go to
/// the passive callback.
template <int N>
std::unique_ptr<Engine<N>> generated_engine(const tendon::sim::PlantConfig<N>& c, const std::string& xml,
                                            const std::string& name, const Options& o) {
  mjModel* m = detail::load_xml_text(xml, name);
  typename Engine<N>::Binding b;
  detail::Law law;
  try {
    for (int j = 0; j < N; ++j) {
      const int id = detail::id_of(m, mjOBJ_JOINT, "q" + std::to_string(j), name, "joint");
      b.joint_qpos[static_cast<std::size_t>(j)] = m->jnt_qposadr[id];
      b.joint_dof[static_cast<std::size_t>(j)] = m->jnt_dofadr[id];
      detail::Law::Limit l;
      l.qpos = m->jnt_qposadr[id];
      l.dof = m->jnt_dofadr[id];
      l.q_min = c.q_min(j);
      l.q_max = c.q_max(j);
      l.stiffness = c.limit_stiffness(j);
      l.damping = c.limit_damping(j);
      l.normal = c.surface.normal(j);
      l.tendon_damping = c.joint_damping(j);
      for (int i = 0; i < N + 1; ++i) {
        l.tendon_stiffness += c.R(j, i) * c.R(j, i) * c.tendon_stiffness(i);
        l.tendon_damping += c.R(j, i) * c.R(j, i) * c.tendon_damping(i);
      }
      law.joints.push_back(l);
    }
    for (int i = 0; i < N + 1; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const int id = detail::id_of(m, mjOBJ_JOINT, "m" + std::to_string(i), name, "joint");
      b.motor_qpos[k] = m->jnt_qposadr[id];
      b.motor_dof[k] = m->jnt_dofadr[id];
      b.actuator[k] = detail::id_of(m, mjOBJ_ACTUATOR, "a" + std::to_string(i), name, "actuator");
      const tendon::sim::MotorParams& p = c.motors[k];
      b.current_per_force[k] = tendon::sim::transmission_ratio(p) / p.torque_constant;
      detail::Law::Tendon t;
      t.stiffness = c.tendon_stiffness(i);
      t.damping = c.tendon_damping(i);
      t.sheath = c.sheath_friction(i);
      t.motor_dof = b.motor_dof[k];
      t.terms.push_back({b.motor_qpos[k], b.motor_dof[k], 1.0, true});
      for (int j = 0; j < N; ++j)
        if (c.R(j, i) != 0.0)
          t.terms.push_back(
              {b.joint_qpos[static_cast<std::size_t>(j)], b.joint_dof[static_cast<std::size_t>(j)], -c.R(j, i), false});
      law.tendons.push_back(t);
    }
  } catch (...) {
    mj_deleteModel(m);
    throw;
  }
  law.surface = c.surface.enabled;
  law.surface_offset = c.surface.offset;
  law.surface_stiffness = c.surface.stiffness;
  law.surface_damping = c.surface.damping;
  law.stick_velocity = c.stick_velocity;
  return std::make_unique<Engine<N>>(m, b, law, o);
}

/// PlantConfig::engine for the twin.
template <int N>
tendon::sim::PlantEngineFactory<N> twin_factory(const Options& o = {}) {
  return [o](const tendon::sim::PlantConfig<N>& c) -> std::unique_ptr<tendon::sim::PlantEngine<N>> {
    return generated_engine<N>(c, twin_mjcf<N>(c, o), "twin", o);
  };
}

/// PlantConfig::engine for the serial chain of `links`.
template <int N>
tendon::sim::PlantEngineFactory<N> serial_factory(const std::vector<Link>& links, const Options& o = {}) {
  return [links, o](const tendon::sim::PlantConfig<N>& c) -> std::unique_ptr<tendon::sim::PlantEngine<N>> {
    return generated_engine<N>(c, serial_mjcf<N>(c, links, o), "serial", o);
  };
}

}  // namespace tendon::mujoco
