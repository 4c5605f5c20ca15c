// The MuJoCo plants of the program (tendon::mujoco): the generated twin and
// serial chain of a finger, and a user's model bound by names (--mjcf).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tendon/mujoco/plant.hpp>

#include "tendon/experiments/common.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "mujoco_plants.hpp"

namespace tendon::experiments {

bool have_mujoco() { return true; }

namespace {

namespace tm = tendon::mujoco;
using tm::detail::num;

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// A figure for a message: six significant digits.
std::string brief(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string degrees(const Eigen::VectorXd& q) {
  std::string out = "(";
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    char b[32];
    std::snprintf(b, sizeof b, "%s%.1f", j ? ", " : "", q(j) * 180.0 / tendon::sim::kPi);
    out += b;
  }
  return out + ")";
}

/// A user's model with its finger, motors, actuators and tendons found.
struct Bound {
  struct Deleter {
    void operator()(mjModel* m) const { mj_deleteModel(m); }
  };
  std::unique_ptr<mjModel, Deleter> model;
  int n = 0;
  std::vector<int> joint, motor, actuator, tendon;  // ids
  std::vector<bool> spatial;                        // per tendon: a spatial tendon (sites, wrapping geoms)
  Eigen::MatrixXd R;                                // N x (N+1) [m]; at q = 0 when a tendon is spatial
  // A spatial tendon's moment arms fitted per entry as polynomials in the
  // entry's joint angle (FingerSpec::R_terms' form): R_terms[c - 1](j, i)
  // multiplies q_j^c; empty when every tendon is fixed.
  std::vector<Eigen::MatrixXd> R_terms;
  double fit_error = 0.0;              // the fit's largest error over the sampled poses [m]
  double dependence = 0.0;             // the largest change of an entry with the other joints over their ranges [m]
  Eigen::VectorXd stiffness, damping;  // of the tendons [N/m], [N·s/m]
  std::vector<tendon::sim::MotorParams> motors;  // equivalent motors
  Eigen::VectorXd inertia, joint_damping;        // per joint, at the reference pose
  Eigen::VectorXd q_min, q_max;                  // [rad]; +-inf when not limited
};

/// Tendon i of r, a fixed tendon (element name `el`): its coefficients
/// into r.R; fail(element, what) throws.
template <class Fail>
void bind_fixed(const mjModel* m, Bound& r, const MjcfBinding& b, int i, const std::string& el, Fail&& fail) {
  const int t = r.tendon[static_cast<std::size_t>(i)];
  bool own_motor = false;
  for (int w = m->tendon_adr[t]; w < m->tendon_adr[t] + m->tendon_num[t]; ++w) {
    const int jid = m->wrap_objid[w];
    const double coef = m->wrap_prm[w];
    const char* jname = mj_id2name(m, mjOBJ_JOINT, jid);
    const std::string jn = jname ? quoted(jname) : "#" + std::to_string(jid);
    const auto motor_it = std::find(r.motor.begin(), r.motor.end(), jid);
    const auto joint_it = std::find(r.joint.begin(), r.joint.end(), jid);
    if (motor_it != r.motor.end()) {
      if (motor_it - r.motor.begin() != i)
        fail(el, "has a coefficient on motor slider " + jn + ", another tendon's (tendon i runs from slider i)");
      if (std::abs(coef - 1.0) > 1e-12)
        fail(el, "its coefficient on motor slider " + jn + " is " + num(coef) +
                     "; the convention (length x_i - (R^T q)_i) needs 1");
      own_motor = true;
    } else if (joint_it != r.joint.end()) {
      r.R(joint_it - r.joint.begin(), i) -= coef;  // a joint listed twice counts twice, as in MuJoCo
    } else {
      fail(el, "has a coefficient on joint " + jn + ", which is not one of the named joints or motor sliders");
    }
  }
  if (!own_motor)
    fail(el, "has no coefficient on its motor slider " + quoted(b.motors[static_cast<std::size_t>(i)]) +
                 " (the convention needs 1)");
  if (std::abs(m->tendon_lengthspring[t]) > 1e-9)
    fail(el, "its spring length is " + num(m->tendon_lengthspring[t]) +
                 " m; the convention needs 0 (slack below x_i - (R^T q)_i = 0)");
}

/// The spatial tendons' lengths and moment arms at pose q of the named
/// joints (every other coordinate at the model's reference, the sliders at
/// 0): MuJoCo's ten_length and -ten_J. Checks that each spatial tendon
/// moves with its own slider one for one and with nothing but the named
/// joints; fail(element, what) throws.
template <class Fail>
void spatial_arms(const mjModel* m, mjData* d, const Bound& r, const MjcfBinding& b, const Eigen::VectorXd& q,
                  Eigen::MatrixXd& arms, Eigen::VectorXd& length, Fail&& fail) {
  const int n = r.n;
  mju_copy(d->qpos, m->qpos0, m->nq);
  for (int i = 0; i < n + 1; ++i) d->qpos[m->jnt_qposadr[r.motor[static_cast<std::size_t>(i)]]] = 0.0;
  for (int j = 0; j < n; ++j) d->qpos[m->jnt_qposadr[r.joint[static_cast<std::size_t>(j)]]] = q(j);
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_tendon(m, d);
  arms = r.R;
  length = Eigen::VectorXd::Zero(n + 1);
  for (int i = 0; i < n + 1; ++i) {
    if (!r.spatial[static_cast<std::size_t>(i)]) continue;
    const int t = r.tendon[static_cast<std::size_t>(i)];
    const std::string el = "tendon " + quoted(b.tendons[static_cast<std::size_t>(i)]);
    length(i) = d->ten_length[t];
    for (int j = 0; j < n; ++j) arms(j, i) = 0.0;
    double own = 0.0;
    tm::detail::Law::for_each_dof(m, d, t, [&](int dof, double jac) {
      const int motor_dof = m->jnt_dofadr[r.motor[static_cast<std::size_t>(i)]];
      if (dof == motor_dof) {
        own = jac;
        return;
      }
      for (int j = 0; j < n; ++j)
        if (dof == m->jnt_dofadr[r.joint[static_cast<std::size_t>(j)]]) {
          arms(j, i) = -jac;
          return;
        }
      if (std::abs(jac) > 1e-9) {
        const int jid = m->dof_jntid[dof];
        const char* jn = mj_id2name(m, mjOBJ_JOINT, jid);
        fail(el, "its length changes with joint " + (jn ? quoted(jn) : "#" + std::to_string(jid)) +
                     ", which is not one of the named joints or its motor slider");
      }
    });
    if (std::abs(own - 1.0) > 1e-6)
      fail(el, "its length changes by " + brief(own) + " m per metre of its motor slider " +
                   quoted(b.motors[static_cast<std::size_t>(i)]) + " at q = " + degrees(q) +
                   " deg; the convention needs 1 (the path leaves the slider's site along "
                   "its axis, to a site fixed in the world)");
  }
}

/// Fits each moment arm of r's spatial tendons as a polynomial in its own
/// joint's angle over the joint's range (the others at 0), to the lowest
/// order up to kMaxArmOrder whose largest error stays within 0.1% of the
/// largest arm, and checks that no entry changes with another joint by
/// more than 1% of the largest arm (a tendon whose guides sit on the links
/// either side of each joint it crosses: docs/mujoco.md). Writes r.R (at
/// q = 0), r.R_terms, r.fit_error and r.dependence; fail(element, what)
/// throws.
template <class Fail>
void fit_spatial(const mjModel* m, Bound& r, const MjcfBinding& b, Fail&& fail) {
  const int n = r.n;
  for (int j = 0; j < n; ++j)
    if (!std::isfinite(r.q_min(j)) || !std::isfinite(r.q_max(j)))
      fail("joint " + quoted(b.joints[static_cast<std::size_t>(j)]),
           "has no range; the spatial tendons' moment arms are fitted over it (limited=\"true\" range=\"...\")");
  struct DataDeleter {
    void operator()(mjData* d) const { mj_deleteData(d); }
  };
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(m));
  mjData* d = data.get();
  Eigen::MatrixXd arms;
  Eigen::VectorXd length;
  // The reference pose: the spring length must be the length there.
  spatial_arms(m, d, r, b, Eigen::VectorXd::Zero(n), arms, length, fail);
  for (int i = 0; i < n + 1; ++i) {
    if (!r.spatial[static_cast<std::size_t>(i)]) continue;
    const int t = r.tendon[static_cast<std::size_t>(i)];
    if (std::abs(m->tendon_lengthspring[t] - length(i)) > 1e-9)
      fail("tendon " + quoted(b.tendons[static_cast<std::size_t>(i)]),
           "its spring length is " + brief(m->tendon_lengthspring[t]) +
               " m, its length at q = 0 with the sliders at 0 " + brief(length(i)) +
               " m; the convention needs them equal (slack below it: leave springlength out)");
  }
  constexpr int kSamples = 41;
  const int orders = kMaxArmOrder + 1;
  // Samples of each joint's range (the others at 0): arms[j][k] at angle[j][k].
  std::vector<Eigen::VectorXd> angle(static_cast<std::size_t>(n));
  std::vector<std::vector<Eigen::MatrixXd>> sampled(static_cast<std::size_t>(n));
  double largest = 0.0;
  for (int j = 0; j < n; ++j) {
    auto& a = angle[static_cast<std::size_t>(j)];
    a.resize(kSamples);
    for (int k = 0; k < kSamples; ++k) {
      a(k) = r.q_min(j) + (r.q_max(j) - r.q_min(j)) * k / (kSamples - 1);
      Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
      q(j) = a(k);
      spatial_arms(m, d, r, b, q, arms, length, fail);
      sampled[static_cast<std::size_t>(j)].push_back(arms);
      largest = std::max(largest, arms.cwiseAbs().maxCoeff());
    }
  }
  r.R_terms.assign(static_cast<std::size_t>(kMaxArmOrder), Eigen::MatrixXd::Zero(n, n + 1));
  r.fit_error = 0.0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n + 1; ++i) {
      if (!r.spatial[static_cast<std::size_t>(i)]) continue;
      const auto& a = angle[static_cast<std::size_t>(j)];
      Eigen::VectorXd y(kSamples);
      for (int k = 0; k < kSamples; ++k) y(k) = sampled[static_cast<std::size_t>(j)][static_cast<std::size_t>(k)](j, i);
      Eigen::VectorXd best;
      double best_error = std::numeric_limits<double>::infinity();
      for (int order = 0; order < orders; ++order) {
        Eigen::MatrixXd v(kSamples, order + 1);
        for (int k = 0; k < kSamples; ++k)
          for (int c = 0; c <= order; ++c) v(k, c) = std::pow(a(k), c);
        const Eigen::VectorXd c = v.colPivHouseholderQr().solve(y);
        const double e = (v * c - y).cwiseAbs().maxCoeff();
        if (e < best_error) {
          best = c;
          best_error = e;
        }
        if (e <= 1e-3 * largest) break;
      }
      r.R(j, i) = best(0);
      for (Eigen::Index c = 1; c < best.size(); ++c) r.R_terms[static_cast<std::size_t>(c - 1)](j, i) = best(c);
      r.fit_error = std::max(r.fit_error, best_error);
    }
  // Drop the powers no entry uses.
  while (!r.R_terms.empty() && r.R_terms.back().isZero(0.0)) r.R_terms.pop_back();
  // Dependence on the other joints: each entry over a grid of every joint's
  // range (5 angles each) against its value with the other joints at 0.

  constexpr int kGrid = 5;
  static_assert((kSamples - 1) % (kGrid - 1) == 0, "the grid's angles are samples");
  auto power = [](int base, int e) {
    int v = 1;
    while (e-- > 0) v *= base;
    return v;
  };
  int combos = 1;
  for (int j = 0; j < n; ++j) combos *= kGrid;
  r.dependence = 0.0;
  for (int c = 0; c < combos; ++c) {
    Eigen::VectorXd q(n);
    int rest = c;
    for (int j = 0; j < n; ++j) {
      q(j) = r.q_min(j) + (r.q_max(j) - r.q_min(j)) * (rest % kGrid) / (kGrid - 1);
      rest /= kGrid;
    }
    spatial_arms(m, d, r, b, q, arms, length, fail);
    for (int i = 0; i < n + 1; ++i) {
      if (!r.spatial[static_cast<std::size_t>(i)]) continue;
      for (int j = 0; j < n; ++j) {
        // Against MuJoCo's own arm at q_j with the others at 0 (grid angle
        // g is sample (kSamples - 1) / (kGrid - 1) g), not the fit.
        const int g = (c / power(kGrid, j)) % kGrid;
        const double alone =
            sampled[static_cast<std::size_t>(j)][static_cast<std::size_t>(g * (kSamples - 1) / (kGrid - 1))](j, i);
        const double off = std::abs(arms(j, i) - alone);
        r.dependence = std::max(r.dependence, off);
        if (off > 1e-2 * largest)
          fail("tendon " + quoted(b.tendons[static_cast<std::size_t>(i)]),
               "its moment arm on joint " + quoted(b.joints[static_cast<std::size_t>(j)]) + " is " +
                   brief(arms(j, i) * 1e3) + " mm at q = " + degrees(q) + " deg, " + brief(alone * 1e3) +
                   " mm with the other joints at 0: it depends on another joint, which the finger file's "
                   "polynomial in its own joint cannot hold (put the tendon's guides on the links either side of "
                   "each joint it crosses)");
      }
    }
  }
}

Bound bind(const MjcfBinding& b) {
  const std::string& file = b.file;
  auto fail = [&](const std::string& element, const std::string& what) -> void {
    throw Error(file + ": " + element + ": " + what);
  };
  if (b.joints.empty()) throw Error(file + ": --mjcf-joints names no joint");
  if (b.motors.size() != b.joints.size() + 1)
    throw Error(file + ": --mjcf-motors names " + std::to_string(b.motors.size()) + " motor sliders; " +
                std::to_string(b.joints.size()) + " joints need " + std::to_string(b.joints.size() + 1));
  if (b.tendons.size() != b.joints.size() + 1)
    throw Error(file + ": --mjcf-tendons names " + std::to_string(b.tendons.size()) + " tendons; " +
                std::to_string(b.joints.size()) + " joints need " + std::to_string(b.joints.size() + 1));
  if (static_cast<int>(b.joints.size()) > kMaxJoints)
    throw Error(file + ": " + std::to_string(b.joints.size()) + " joints; tendon-sim handles 1 to " +
                std::to_string(kMaxJoints));
  char error[1000] = "";
  Bound r;
  r.model.reset(mj_loadXML(file.c_str(), nullptr, error, sizeof error));
  if (!r.model) throw Error(file + ": MuJoCo cannot load it: " + tm::detail::one_line(error));
  mjModel* m = r.model.get();
  const int n = static_cast<int>(b.joints.size());
  r.n = n;
  if (m->opt.disableflags & mjDSBL_PASSIVE)
    fail("option", "passive forces are disabled (<flag passive=\"disable\"/>), and the tendons' springs are one");
  auto find = [&](int type, const std::string& name, const char* what) {
    const int id = mj_name2id(m, type, name.c_str());
    if (id < 0) fail(std::string(what) + " " + quoted(name), "no such element in the model");
    return id;
  };
  for (const auto& name : b.joints) {
    const int id = find(mjOBJ_JOINT, name, "joint");
    if (m->jnt_type[id] != mjJNT_HINGE) fail("joint " + quoted(name), "is not a hinge (a finger joint must be one)");
    if (std::count(r.joint.begin(), r.joint.end(), id)) fail("joint " + quoted(name), "is named twice");
    r.joint.push_back(id);
  }
  for (const auto& name : b.motors) {
    const int id = find(mjOBJ_JOINT, name, "motor slider");
    if (m->jnt_type[id] != mjJNT_SLIDE) fail("motor slider " + quoted(name), "is not a slide joint");
    if (std::count(r.motor.begin(), r.motor.end(), id) || std::count(r.joint.begin(), r.joint.end(), id))
      fail("motor slider " + quoted(name), "is named twice");
    r.motor.push_back(id);
  }
  r.R = Eigen::MatrixXd::Zero(n, n + 1);
  r.stiffness.resize(n + 1);
  r.damping.resize(n + 1);
  for (int i = 0; i < n + 1; ++i) {
    const std::string& name = b.tendons[static_cast<std::size_t>(i)];
    const std::string el = "tendon " + quoted(name);
    const int t = find(mjOBJ_TENDON, name, "tendon");
    if (std::count(r.tendon.begin(), r.tendon.end(), t)) fail(el, "is named twice");
    r.tendon.push_back(t);
    const int first = m->tendon_adr[t];
    const bool spatial = m->tendon_num[t] > 0 && m->wrap_type[first] != mjWRAP_JOINT;
    r.spatial.push_back(spatial);
    if (!spatial) {
      bind_fixed(m, r, b, i, el, fail);
    } else {
      for (int w = first; w < first + m->tendon_num[t]; ++w)
        if (m->wrap_type[w] == mjWRAP_PULLEY)
          fail(el, "has a pulley (a branched tendon); a finger's tendon runs from its motor slider to one anchor");
    }
    r.stiffness(i) = m->tendon_stiffness[t];
    r.damping(i) = m->tendon_damping[t];
    if (!(r.stiffness(i) > 0.0))
      fail(el, "its stiffness is " + num(r.stiffness(i)) + "; the pull-only spring needs a stiffness above 0");
    if (r.damping(i) < 0.0) fail(el, "its damping is negative");
  }
  // The model's mass matrix at its reference pose: the joints' inertia and
  // the sliders' mass.
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  std::vector<mjtNum> full(static_cast<std::size_t>(m->nv) * static_cast<std::size_t>(m->nv));
  mj_fullM(m, full.data(), d->qM);
  mj_deleteData(d);
  auto diag = [&](int dof) { return full[static_cast<std::size_t>(dof) * static_cast<std::size_t>(m->nv + 1)]; };
  r.inertia.resize(n);
  r.joint_damping.resize(n);
  r.q_min.resize(n);
  r.q_max.resize(n);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    const int id = r.joint[static_cast<std::size_t>(j)];
    r.inertia(j) = diag(m->jnt_dofadr[id]);
    r.joint_damping(j) = m->dof_damping[m->jnt_dofadr[id]];
    const bool lim = m->jnt_limited[id] != 0;
    r.q_min(j) = lim ? m->jnt_range[2 * id] : -kInf;
    r.q_max(j) = lim ? m->jnt_range[2 * id + 1] : kInf;
    if (!(r.q_min(j) <= 0.0) || !(r.q_max(j) >= 0.0))
      fail("joint " + quoted(b.joints[static_cast<std::size_t>(j)]), "its range does not contain 0, the start");
  }
  if (std::count(r.spatial.begin(), r.spatial.end(), true) > 0) fit_spatial(m, r, b, fail);
  for (int i = 0; i < n + 1; ++i) {
    const std::string& name = b.motors[static_cast<std::size_t>(i)];
    const std::string el = "motor slider " + quoted(name);
    const int jid = r.motor[static_cast<std::size_t>(i)];
    int act = -1;
    for (int a = 0; a < m->nu; ++a)
      if (m->actuator_trntype[a] == mjTRN_JOINT && m->actuator_trnid[2 * a] == jid) {
        if (act >= 0) fail(el, "more than one actuator drives it");
        act = a;
      }
    if (act < 0) fail(el, "no actuator drives it (the controller's voltage is an actuator's control)");
    const char* an = mj_id2name(m, mjOBJ_ACTUATOR, act);
    const std::string ael = "actuator " + (an ? quoted(an) : "#" + std::to_string(act));
    if (m->actuator_dyntype[act] != mjDYN_NONE) fail(ael, "has activation dynamics; the binding needs dyntype none");
    if (m->actuator_gaintype[act] != mjGAIN_FIXED) fail(ael, "its gain is not fixed");
    const mjtNum* bias = m->actuator_biasprm + act * mjNBIAS;
    if (m->actuator_biastype[act] != mjBIAS_NONE &&
        (m->actuator_biastype[act] != mjBIAS_AFFINE || bias[0] != 0.0 || bias[1] != 0.0))
      fail(ael, "has a constant or position bias; only a velocity term (back-EMF) is taken");
    const double gear = m->actuator_gear[6 * act];
    const double gain = m->actuator_gainprm[act * mjNGAIN] * gear;
    const double emf = m->actuator_biastype[act] == mjBIAS_AFFINE ? -bias[2] * gear * gear : 0.0;
    if (!(gain > 0.0))
      fail(ael, "its gain times gear is " + num(gain) +
                    "; a positive control must move the slider along its axis, which stretches the tendon");
    if (emf < 0.0) fail(ael, "its velocity term pushes along the velocity (biasprm[2] must be <= 0)");
    if (!m->actuator_ctrllimited[act])
      fail(ael, "has no ctrlrange; the controller needs its voltage limit (ctrllimited, ctrlrange)");
    const double vmax = std::min(-m->actuator_ctrlrange[2 * act], m->actuator_ctrlrange[2 * act + 1]);
    if (!(vmax > 0.0)) fail(ael, "its ctrlrange does not contain 0 on both sides");
    double fmax = kInf;
    if (m->actuator_forcelimited[act])
      fmax = std::abs(gear) * std::min(-m->actuator_forcerange[2 * act], m->actuator_forcerange[2 * act + 1]);
    if (!(fmax > 0.0)) fail(ael, "its forcerange does not contain 0 on both sides");
    const double damping = m->dof_damping[m->jnt_dofadr[jid]];
    const double mass = diag(m->jnt_dofadr[jid]);
    if (!(damping + emf > 0.0))
      fail(el, "has no viscous damping (its own or the actuator's velocity term): G(0) would be infinite");
    tendon::sim::MotorParams p;
    p.resistance = 1.0;
    p.inductance = 1.0e-6;  // MuJoCo has none; tiny, so that the analysis's electrical pole is far away
    p.gear_ratio = 1.0;
    p.screw_lead = 2.0 * tendon::sim::kPi;  // rho = 1 m/rad
    p.torque_constant = gain;
    p.back_emf_constant = emf / gain;
    p.viscous_friction = damping;
    p.rotor_inertia = mass;
    p.gear_inertia = 0.0;
    p.rated_voltage = vmax;
    p.current_limit = fmax / gain;
    r.motors.push_back(p);
    r.actuator.push_back(act);
  }
  return r;
}

/// The engine of a bound model: MuJoCo's two-sided tendon spring off, the
/// pull-only one in the passive callback.
template <int N>
std::unique_ptr<tm::Engine<N>> mjcf_engine(const MjcfBinding& b, const tendon::sim::PlantConfig<N>& c, double step) {
  Bound r = bind(b);
  mjModel* m = r.model.get();
  typename tm::Engine<N>::Binding eb;
  tm::detail::Law law;
  law.stick_velocity = c.stick_velocity;
  for (int j = 0; j < N; ++j) {
    const int id = r.joint[static_cast<std::size_t>(j)];
    eb.joint_qpos[static_cast<std::size_t>(j)] = m->jnt_qposadr[id];
    eb.joint_dof[static_cast<std::size_t>(j)] = m->jnt_dofadr[id];
  }
  for (int i = 0; i < N + 1; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int jid = r.motor[k], act = r.actuator[k], t = r.tendon[k];
    eb.motor_qpos[k] = m->jnt_qposadr[jid];
    eb.motor_dof[k] = m->jnt_dofadr[jid];
    eb.actuator[k] = act;
    // The equivalent motor of finger_from_mjcf (rho = 1 m/rad).
    eb.current_per_force[k] = tendon::sim::transmission_ratio(c.motors[k]) / c.motors[k].torque_constant;
    tm::detail::Law::Tendon td;
    td.stiffness = c.tendon_stiffness(i);
    td.damping = c.tendon_damping(i);
    td.sheath = c.sheath_friction(i);
    td.motor_dof = eb.motor_dof[k];
    if (r.spatial[k]) {
      td.spatial = t;  // MuJoCo's length and Jacobian; slack below the spring length (bind() checked it)
      td.rest = m->tendon_lengthspring[t];
    } else {
      for (int w = m->tendon_adr[t]; w < m->tendon_adr[t] + m->tendon_num[t]; ++w) {
        const int wj = m->wrap_objid[w];
        td.terms.push_back({m->jnt_qposadr[wj], m->jnt_dofadr[wj], m->wrap_prm[w], wj == jid});
      }
    }
    law.tendons.push_back(td);
    m->tendon_stiffness[t] = 0.0;  // MuJoCo's spring pushes too: off
    m->tendon_damping[t] = 0.0;
  }
  tm::Options o;
  o.timestep = step > 0.0 ? step : m->opt.timestep;  // the model's own unless --mujoco-timestep
  o.contact_timestep = o.timestep;                   // the model's contacts are its own
  o.integrator = m->opt.integrator;
  return std::make_unique<tm::Engine<N>>(r.model.release(), eb, law, o);
}

}  // namespace

template <int N>
tendon::sim::PlantEngineFactory<N> mujoco_engine(const PlantChoice& p, const FingerSpec& finger) {
  tm::Options o;
  o.timestep = p.timestep > 0.0 ? p.timestep : 1.0e-3;
  switch (p.kind) {
    case PlantKind::mujoco: return tm::twin_factory<N>(o);
    case PlantKind::mujoco_serial: {
      std::vector<tm::Link> links;
      for (int j = 0; j < N; ++j)
        links.push_back({finger.link_mass(j), finger.link_length(j), finger.link_axis[static_cast<std::size_t>(j)]});
      return tm::serial_factory<N>(links, o);
    }
    case PlantKind::mjcf: {
      const MjcfBinding b = p.mjcf;
      const double step = p.timestep;
      return [b, step](const tendon::sim::PlantConfig<N>& c) -> std::unique_ptr<tendon::sim::PlantEngine<N>> {
        return mjcf_engine<N>(b, c, step);
      };
    }
    default: break;
  }
  throw Error("not a MuJoCo plant");
}

Eigen::MatrixXd map_from_mjcf(const MjcfBinding& b) { return bind(b).R; }

MjcfArms mjcf_arms(const MjcfBinding& b, const Eigen::VectorXd& q) {
  const Bound r = bind(b);
  if (q.size() != r.n)
    throw Error(b.file + ": --pose-deg takes " + std::to_string(r.n) + " angles (one per --mjcf-joints joint), got " +
                std::to_string(q.size()));
  MjcfArms out;
  out.spatial = !r.R_terms.empty() || std::count(r.spatial.begin(), r.spatial.end(), true) > 0;
  out.fit_error = r.fit_error;
  out.dependence = r.dependence;
  // R + q (C_1 + q (C_2 + ...)), row j by q_j (FingerSpec::R_at).
  out.fitted = Eigen::MatrixXd::Zero(r.R.rows(), r.R.cols());
  for (std::size_t c = r.R_terms.size(); c >= 1; --c) out.fitted = q.asDiagonal() * (out.fitted + r.R_terms[c - 1]);
  out.fitted += r.R;
  out.mujoco = r.R;
  if (out.spatial) {
    std::unique_ptr<mjData, void (*)(mjData*)> d(mj_makeData(r.model.get()), mj_deleteData);
    Eigen::VectorXd length;
    auto fail = [&](const std::string& element, const std::string& what) -> void {
      throw Error(b.file + ": " + element + ": " + what);
    };
    spatial_arms(r.model.get(), d.get(), r, b, q, out.mujoco, length, fail);
  }
  return out;
}

FingerSpec finger_from_mjcf(const MjcfBinding& b, const FingerSpec* base) {
  const Bound r = bind(b);
  const int n = r.n;
  double weakest = std::numeric_limits<double>::infinity();
  for (const auto& p : r.motors) weakest = std::min(weakest, tendon::sim::max_tension(p));
  if (base && base->n() != n)
    throw Error(b.file + ": binds " + std::to_string(n) + " joints, the finger file " + base->source + " has " +
                std::to_string(base->n()));
  const double f_max = base ? base->f_max : 0.8 * weakest;
  const double f_min = base ? base->f_min : f_max / 20.0;
  // The map and limits through the finger file's checks (the library's
  // refusal, condition (15)).
  const std::string stem = b.file.substr(b.file.find_last_of('/') + 1);
  nlohmann::json js;
  js["name"] = stem;
  js["joints"] = b.joints;
  for (int j = 0; j < n; ++j) {
    nlohmann::json row = nlohmann::json::array();
    for (int i = 0; i < n + 1; ++i) {
      if (r.R_terms.empty()) {
        row.push_back(r.R(j, i));
        continue;
      }
      // The fitted polynomial, lowest power first (docs/your-finger.md).
      std::vector<double> poly{r.R(j, i)};
      for (const Eigen::MatrixXd& c : r.R_terms) poly.push_back(c(j, i));
      while (poly.size() > 1 && poly.back() == 0.0) poly.pop_back();
      if (poly.size() == 1) {
        row.push_back(poly[0]);
      } else {
        row.push_back(poly);
      }
    }
    js["R"].push_back(row);
  }
  if (!r.R_terms.empty()) {
    // The range the fit holds over, and which the file's checks cover.
    std::vector<double> lo, hi;
    for (int j = 0; j < n; ++j) {
      lo.push_back(r.q_min(j) * 180.0 / tendon::sim::kPi);
      hi.push_back(r.q_max(j) * 180.0 / tendon::sim::kPi);
    }
    js["finger"] = {{"q_min_deg", lo}, {"q_max_deg", hi}};
  }
  js["f_min"] = f_min;
  js["f_max"] = f_max;
  // K of (22): the built-in finger's proximal joint's for every joint.
  const double k = builtin_finger().stiffness(std::min<Eigen::Index>(1, builtin_finger().stiffness.size() - 1));
  js["stiffness"] = std::vector<double>(static_cast<std::size_t>(n), k);
  FingerSpec f;
  try {
    f = parse_finger(js.dump(), b.file, &builtin_finger());
  } catch (const Error& e) {
    throw Error(b.file + ": tendons " + b.tendons.front() + ".." + b.tendons.back() +
                ": the map or the limits they give are refused: " + std::string(e.what()).substr(b.file.size() + 2));
  }
  if (base) {
    const FingerSpec keep = f;
    f = *base;
    f.R = keep.R;
    f.R_terms = keep.R_terms;
    f.joints = keep.joints;
  } else {
    f.step_deg.resize(n);
    for (int j = 0; j < n; ++j) {
      // A step of 30 deg, or 60% of the way to the nearer limit in the
      // direction of flexion.
      const double hi = r.q_max(j) * 180.0 / tendon::sim::kPi;
      f.step_deg(j) = std::min(30.0, 0.6 * hi);
    }
    f.defaulted.clear();
  }
  f.name = stem;
  f.source = b.file;
  if (std::count(r.spatial.begin(), r.spatial.end(), true) > 0) {
    char note[300];
    std::snprintf(note, sizeof note,
                  "the spatial tendons' moment arms are fitted as polynomials in each joint's angle over its range: "
                  "largest error %.4f mm, largest change with another joint %.4f mm (map --mjcf ... --pose-deg "
                  "compares them at a pose)",
                  r.fit_error * 1e3, r.dependence * 1e3);
    f.warnings.push_back(note);
  }
  f.actuators = r.motors;
  f.tendon_stiffness = r.stiffness;
  f.tendon_damping = r.damping;
  f.inertia = r.inertia;
  f.damping = r.joint_damping;
  f.q_min_deg = r.q_min * (180.0 / tendon::sim::kPi);
  f.q_max_deg = r.q_max * (180.0 / tendon::sim::kPi);
  return f;
}

TENDON_MUJOCO_ENGINES

}  // namespace tendon::experiments
