#pragma once
/// \file
/// The plant's equations (host only, internal to tendon::sim::Plant): the
/// state vector's layout, the parameters the right-hand side reads, the
/// right-hand side itself, the stored energy and the linear model that
/// holds while nothing switches. The model: docs/plant.md#model.

#include <array>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>

#include "tendon/sim/actuator.hpp"
#include "tendon/sim/plant_config.hpp"

namespace tendon::sim::detail {

/// An array bound from a dimension (an int, as Eigen's are).
constexpr std::size_t array_size(int n) noexcept { return static_cast<std::size_t>(n); }

/// The equations of an N-joint plant on its state vector y, a plain array
/// of scalars (what the 1 kHz loop pays for; it stays fast in an
/// unoptimised sanitizer build too): the N + 1 motor currents, actuator
/// positions and actuator velocities, then the N joint angles and joint
/// velocities. The inputs held over a step are the N + 1 voltages after
/// saturation, then the N external joint torques.
template <int N>
class PlantDynamics {
 public:
  static constexpr int kTendons = N + 1;
  /// Where each block of y starts (k-th tendon or j-th joint: add k or j).
  static constexpr int kFirstCurrent = 0;                   ///< motor current [A]
  static constexpr int kFirstPosition = kTendons;           ///< actuator position x [m]
  static constexpr int kFirstVelocity = 2 * kTendons;       ///< actuator velocity xdot [m/s]
  static constexpr int kFirstAngle = 3 * kTendons;          ///< joint angle q [rad]
  static constexpr int kFirstAngleRate = 3 * kTendons + N;  ///< joint velocity qdot [rad/s]
  static constexpr int kStateSize = 3 * kTendons + 2 * N;   ///< length of y
  static constexpr int kFirstVoltage = 0;                   ///< in the inputs [V]
  static constexpr int kFirstExternalTorque = kTendons;     ///< in the inputs [N*m]
  static constexpr int kInputSize = kTendons + N;           ///< length of the inputs
  using HoldMask = std::array<bool, static_cast<std::size_t>(N) + 1>;
  using StateMatrix = Eigen::Matrix<double, kStateSize, kStateSize>;
  using InputMatrix = Eigen::Matrix<double, kStateSize, kInputSize>;
  /// What the linear model leaves out where the arms change with the pose
  /// (residual()): per tendon a tension [N], then per joint a torque [N*m].
  static constexpr int kResidualSize = kTendons + N;
  using ResidualMatrix = Eigen::Matrix<double, kStateSize, kResidualSize>;
  /// Moment arms as the linear model takes them: arms[k][j] = R(j, k) [m].
  using ArmTable = double[array_size(kTendons)][array_size(N)];

  /// One actuator with its tendon, in the units of MotorParams.
  /// The motor's parameters as given, and what follows from them.
  struct Actuator : MotorParams {
    double transmission_ratio;  ///< rho [m/rad]
    double shaft_inertia;       ///< J [kg*m^2]
    double tendon_stiffness;    ///< k of (11) [N/m]
    double tendon_damping;      ///< c [N*s/m]
    double sheath_friction;     ///< mu theta (0: none)
  };
  /// One joint, with its limits and its row of the surface normal.
  struct Joint {
    double inertia, damping, q_min, q_max, limit_stiffness, limit_damping, surface_normal;
  };

  /// The parameters of a valid configuration (validate(config) empty).
  explicit PlantDynamics(const PlantConfig<N>& config) noexcept
      : surface_(config.surface), stick_velocity_(config.stick_velocity) {
    for (int k = 0; k < kTendons; ++k) {
      const MotorParams& m = config.motors[static_cast<std::size_t>(k)];
      Actuator& a = actuator_[k];
      static_cast<MotorParams&>(a) = m;
      a.transmission_ratio = transmission_ratio(m);
      a.shaft_inertia = shaft_inertia(m);
      a.tendon_stiffness = config.tendon_stiffness(k);
      a.tendon_damping = config.tendon_damping(k);
      a.sheath_friction = config.sheath_friction(k);
      if (a.sheath_friction > 0.0) any_sheath_friction_ = true;
      for (int j = 0; j < N; ++j) {
        moment_arm_[k][j] = config.R(j, k);
        for (int c = 0; c < kArmTerms; ++c) {
          arm_term_[c][k][j] = config.arm_terms[static_cast<std::size_t>(c)](j, k);
          if (arm_term_[c][k][j] != 0.0) pose_dependent_ = true;
        }
      }
    }
    for (int j = 0; j < N; ++j) {
      Joint& b = joint_[j];
      b.inertia = config.joint_inertia(j);
      b.damping = config.joint_damping(j);
      b.q_min = config.q_min(j);
      b.q_max = config.q_max(j);
      b.limit_stiffness = config.limit_stiffness(j);
      b.limit_damping = config.limit_damping(j);
      b.surface_normal = config.surface.normal(j);
    }
  }

  const Actuator& actuator(int k) const noexcept { return actuator_[k]; }
  const Joint& joint(int j) const noexcept { return joint_[j]; }
  /// R(j, k) of (1) [m] (at q = 0 when the arms change with the pose).
  double moment_arm(int k, int j) const noexcept { return moment_arm_[k][j]; }
  /// R(j, k) at state y [m]: R_jk(q_j).
  double moment_arm(const double* y, int k, int j) const noexcept {
    if (!pose_dependent_) return moment_arm_[k][j];
    return moment_arm_at(y[kFirstAngle + j], k, j);
  }
  /// R(j, k) at joint angle q_j [rad] [m].
  double moment_arm_at(double q_j, int k, int j) const noexcept {
    double r = 0.0;
    for (int c = kArmTerms - 1; c >= 0; --c) r = (r + arm_term_[c][k][j]) * q_j;
    return r + moment_arm_[k][j];
  }
  /// The moment arms at the pose q (N angles [rad]).
  void arms_at(const double* q, ArmTable& arms) const noexcept {
    for (int k = 0; k < kTendons; ++k)
      for (int j = 0; j < N; ++j) arms[k][j] = moment_arm_at(q[j], k, j);
  }
  /// The largest |dR_jk / dq_j| over |q_j| <= q_bound, per joint j, bounded
  /// term by term [m/rad].
  double arm_slope_bound(int j, double q_bound) const noexcept {
    double most = 0.0;
    for (int k = 0; k < kTendons; ++k) {
      double d = 0.0, power = 1.0;
      for (int c = 0; c < kArmTerms; ++c) {
        d += (c + 1) * std::abs(arm_term_[c][k][j]) * power;
        power *= q_bound;
      }
      most = d > most ? d : most;
    }
    return most;
  }
  /// Whether the moment arms change with the pose (PlantConfig::arm_terms).
  bool pose_dependent() const noexcept { return pose_dependent_; }
  /// Whether any tendon has sheath friction (then nothing is linear).
  bool any_sheath_friction() const noexcept { return any_sheath_friction_; }
  const SurfaceConfig<N>& surface() const noexcept { return surface_; }

  /// Stretch x_k - (R^T q)_k of tendon k [m]; negative when slack. With
  /// arms that change with the pose, x_k - sum_j integral_0^{q_j} R_jk.
  double stretch(const double* y, int k) const noexcept {
    double rq = 0.0;
    if (!pose_dependent_) {
      for (int j = 0; j < N; ++j) rq += moment_arm_[k][j] * y[kFirstAngle + j];
      return y[kFirstPosition + k] - rq;
    }
    for (int j = 0; j < N; ++j) {
      const double q = y[kFirstAngle + j];
      double l = 0.0;  // integral_0^q sum_c C_c q^c = q (C_0 + q (C_1 / 2 + q (C_2 / 3 + q C_3 / 4)))
      for (int c = kArmTerms - 1; c >= 0; --c) l = (l + arm_term_[c][k][j] / (c + 2)) * q;
      rq += (l + moment_arm_[k][j]) * q;
    }
    return y[kFirstPosition + k] - rq;
  }
  /// Its time derivative [m/s].
  double stretch_rate(const double* y, int k) const noexcept {
    double rqd = 0.0;
    for (int j = 0; j < N; ++j) rqd += moment_arm(y, k, j) * y[kFirstAngleRate + j];
    return y[kFirstVelocity + k] - rqd;
  }

  /// The sheath's factor: the actuator side's tension over the tendon's,
  /// for tendon k at state y (1 without friction).
  double sheath_factor(const double* y, int k) const noexcept {
    const double wrap = actuator_[k].sheath_friction;
    if (!(wrap > 0.0)) return 1.0;
    double sigma = y[kFirstVelocity + k] / stick_velocity_;
    sigma = sigma > 1.0 ? 1.0 : (sigma < -1.0 ? -1.0 : sigma);
    return std::exp(wrap * sigma);
  }

  /// Tension of (11) with damping while taut, never compressive [N], from
  /// the stretch s [m] and its rate sd [m/s].
  double tension(int k, double s, double sd) const noexcept {
    if (!(s > 0.0)) return 0.0;
    const double t = actuator_[k].tendon_stiffness * s + actuator_[k].tendon_damping * sd;
    return t > 0.0 ? t : 0.0;
  }

  /// Adds the joint-limit and surface torques of state y to tau [N*m];
  /// returns the surface force [N].
  double add_contact(const double* y, double* tau) const noexcept {
    double p = -surface_.offset;
    double pd = 0.0;
    for (int j = 0; j < N; ++j) {
      const Joint& b = joint_[j];
      const double q = y[kFirstAngle + j];
      const double qd = y[kFirstAngleRate + j];
      if (q < b.q_min) {
        const double push = b.limit_stiffness * (b.q_min - q) - b.limit_damping * qd;
        if (push > 0.0) tau[j] += push;
      } else if (q > b.q_max) {
        const double push = b.limit_stiffness * (q - b.q_max) + b.limit_damping * qd;
        if (push > 0.0) tau[j] -= push;
      }
      p += b.surface_normal * q;
      pd += b.surface_normal * qd;
    }
    if (!surface_.enabled || !(p > 0.0)) return 0.0;
    const double lambda = surface_.stiffness * p + surface_.damping * pd;
    if (!(lambda > 0.0)) return 0.0;
    for (int j = 0; j < N; ++j) tau[j] -= joint_[j].surface_normal * lambda;
    return lambda;
  }

  /// dy = y' at state y under the inputs and the brakes `held`.
  void derivative(const double* y, const double* input, const HoldMask& held, double* dy) const noexcept {
    double tau[array_size(N)];
    for (int j = 0; j < N; ++j) tau[j] = input[kFirstExternalTorque + j] - joint_[j].damping * y[kFirstAngleRate + j];
    for (int k = 0; k < kTendons; ++k) {
      const Actuator& a = actuator_[k];
      const double f_tendon = tension(k, stretch(y, k), stretch_rate(y, k));
      for (int j = 0; j < N; ++j) tau[j] += moment_arm(y, k, j) * f_tendon;
      const double f = any_sheath_friction_ ? f_tendon * sheath_factor(y, k) : f_tendon;  // on the actuator
      const double i = y[kFirstCurrent + k];
      const double v = y[kFirstVelocity + k];
      const double omega = v / a.transmission_ratio;
      // The amplifier holds the current within its limit: at the limit it
      // lowers its voltage just enough that the current stops growing. The
      // torque uses the limited current, so that a Runge-Kutta stage that
      // overshoots the limit never pushes harder than the limit allows.
      double di = (input[kFirstVoltage + k] - a.resistance * i - a.back_emf_constant * omega) / a.inductance;
      if ((i >= a.current_limit && di > 0.0) || (i <= -a.current_limit && di < 0.0)) di = 0.0;
      dy[kFirstCurrent + k] = di;
      if (held[static_cast<std::size_t>(k)]) {
        dy[kFirstPosition + k] = 0.0;
        dy[kFirstVelocity + k] = 0.0;
      } else {
        const double i_torque = i > a.current_limit ? a.current_limit : (i < -a.current_limit ? -a.current_limit : i);
        dy[kFirstPosition + k] = v;
        dy[kFirstVelocity + k] =
            a.transmission_ratio *
            (a.torque_constant * i_torque - a.viscous_friction * omega - a.transmission_ratio * f) / a.shaft_inertia;
      }
    }
    add_contact(y, tau);
    for (int j = 0; j < N; ++j) {
      dy[kFirstAngle + j] = y[kFirstAngleRate + j];
      dy[kFirstAngleRate + j] = tau[j] / joint_[j].inertia;
    }
  }

  /// Holds every current of y within its limit.
  void clamp_currents(double* y) const noexcept {
    for (int k = 0; k < kTendons; ++k) {
      const double limit = actuator_[k].current_limit;
      if (y[kFirstCurrent + k] > limit) y[kFirstCurrent + k] = limit;
      if (y[kFirstCurrent + k] < -limit) y[kFirstCurrent + k] = -limit;
    }
  }

  /// Energy stored at state y [J]: magnetic, kinetic, elastic of the taut
  /// tendons, the passed joint limits and the surface.
  double energy(const double* y) const noexcept {
    double e = 0.0;
    for (int k = 0; k < kTendons; ++k) {
      const Actuator& a = actuator_[k];
      const double i = y[kFirstCurrent + k];
      const double w = y[kFirstVelocity + k] / a.transmission_ratio;
      e += 0.5 * a.inductance * i * i + 0.5 * a.shaft_inertia * w * w;
      const double s = stretch(y, k);
      if (s > 0.0) e += 0.5 * a.tendon_stiffness * s * s;
    }
    double p = -surface_.offset;
    for (int j = 0; j < N; ++j) {
      const Joint& b = joint_[j];
      const double q = y[kFirstAngle + j];
      const double qd = y[kFirstAngleRate + j];
      e += 0.5 * b.inertia * qd * qd;
      if (q < b.q_min) e += 0.5 * b.limit_stiffness * (b.q_min - q) * (b.q_min - q);
      if (q > b.q_max) e += 0.5 * b.limit_stiffness * (q - b.q_max) * (q - b.q_max);
      p += b.surface_normal * q;
    }
    if (surface_.enabled && p > 0.0) e += 0.5 * surface_.stiffness * p * p;
    return e;
  }

  /// The equations where nothing switches (every tendon taut, every current
  /// inside its limit, no joint limit, surface or brake engaged):
  /// y' = a y + b [u; tau_e]. With arms that change with the pose, the
  /// equations with the arms at q = 0 held constant.
  void linear_model(StateMatrix& a, InputMatrix& b) const noexcept { linear_model(moment_arm_, a, b); }

  /// Where the arms change with the pose, the equations are
  /// y' = a y + b [u; tau_e] + b_r r(y) with a and b those of constant arms
  /// `arms` (a pose's, linear_model(arms, ...)) and r(y) what they leave
  /// out (residual(arms, y)): b_r puts r's tensions on the actuators and
  /// its torques on the joints.
  void residual_model(ResidualMatrix& br) const noexcept {
    br.setZero();
    for (int k = 0; k < kTendons; ++k) {
      const Actuator& m = actuator_[k];
      br(kFirstVelocity + k, k) = -m.transmission_ratio * m.transmission_ratio / m.shaft_inertia;
    }
    for (int j = 0; j < N; ++j) br(kFirstAngleRate + j, kTendons + j) = 1.0 / joint_[j].inertia;
  }

  /// r(y) of residual_model() at state y, every tendon taut: per tendon k,
  /// its tension minus the linear model's, k (s - x + arms^T q) + c (ds/dt -
  /// xdot + arms^T qdot) [N]; per joint j, the tendons' torque minus the
  /// model's, sum_k R_jk(q) f_k - arms[k][j] f_lin,k [N*m].
  void residual(const ArmTable& arms, const double* y, double* r) const noexcept {
    double tau[array_size(N)];
    for (int j = 0; j < N; ++j) tau[j] = 0.0;
    for (int k = 0; k < kTendons; ++k) {
      const Actuator& a = actuator_[k];
      double s_lin = y[kFirstPosition + k], sd_lin = y[kFirstVelocity + k];
      for (int j = 0; j < N; ++j) {
        s_lin -= arms[k][j] * y[kFirstAngle + j];
        sd_lin -= arms[k][j] * y[kFirstAngleRate + j];
      }
      const double f_lin = a.tendon_stiffness * s_lin + a.tendon_damping * sd_lin;
      // The arms at y once, for the stretch's rate (as stretch_rate()) and the torque.
      double arm[array_size(N)];
      double rqd = 0.0;
      for (int j = 0; j < N; ++j) {
        arm[j] = moment_arm(y, k, j);
        rqd += arm[j] * y[kFirstAngleRate + j];
      }
      const double f = tension(k, stretch(y, k), y[kFirstVelocity + k] - rqd);
      r[k] = f - f_lin;
      for (int j = 0; j < N; ++j) tau[j] += arm[j] * f - arms[k][j] * f_lin;
    }
    for (int j = 0; j < N; ++j) r[kTendons + j] = tau[j];
  }

  /// linear_model() with the constant arms `arms`.
  void linear_model(const ArmTable& arms, StateMatrix& a, InputMatrix& b) const noexcept {
    a.setZero();
    b.setZero();
    for (int k = 0; k < kTendons; ++k) {
      const Actuator& m = actuator_[k];
      const double rho = m.transmission_ratio;
      // L di/dt = u - R i - Ke v / rho
      a(kFirstCurrent + k, kFirstCurrent + k) = -m.resistance / m.inductance;
      a(kFirstCurrent + k, kFirstVelocity + k) = -m.back_emf_constant / (rho * m.inductance);
      b(kFirstCurrent + k, kFirstVoltage + k) = 1.0 / m.inductance;
      a(kFirstPosition + k, kFirstVelocity + k) = 1.0;
      // J dv/dt = rho (Kt i - b v / rho - rho f), f = k s + c ds/dt
      const double g = rho * rho / m.shaft_inertia;
      a(kFirstVelocity + k, kFirstCurrent + k) = rho * m.torque_constant / m.shaft_inertia;
      a(kFirstVelocity + k, kFirstVelocity + k) = -m.viscous_friction / m.shaft_inertia - g * m.tendon_damping;
      a(kFirstVelocity + k, kFirstPosition + k) = -g * m.tendon_stiffness;
      for (int j = 0; j < N; ++j) {
        a(kFirstVelocity + k, kFirstAngle + j) = g * m.tendon_stiffness * arms[k][j];
        a(kFirstVelocity + k, kFirstAngleRate + j) = g * m.tendon_damping * arms[k][j];
      }
    }
    for (int j = 0; j < N; ++j) {
      const Joint& jt = joint_[j];
      a(kFirstAngle + j, kFirstAngleRate + j) = 1.0;
      a(kFirstAngleRate + j, kFirstAngleRate + j) = -jt.damping / jt.inertia;
      b(kFirstAngleRate + j, kFirstExternalTorque + j) = 1.0 / jt.inertia;
      for (int k = 0; k < kTendons; ++k) {
        const double kr = arms[k][j] / jt.inertia;
        a(kFirstAngleRate + j, kFirstPosition + k) += kr * actuator_[k].tendon_stiffness;
        a(kFirstAngleRate + j, kFirstVelocity + k) += kr * actuator_[k].tendon_damping;
        for (int l = 0; l < N; ++l) {
          a(kFirstAngleRate + j, kFirstAngle + l) -= kr * actuator_[k].tendon_stiffness * arms[k][l];
          a(kFirstAngleRate + j, kFirstAngleRate + l) -= kr * actuator_[k].tendon_damping * arms[k][l];
        }
      }
    }
  }

 private:
  Actuator actuator_[array_size(kTendons)] = {};
  Joint joint_[array_size(N)] = {};
  static constexpr int kArmTerms = 3;                                     // PlantConfig::arm_terms
  double moment_arm_[array_size(kTendons)][array_size(N)] = {};           // R transposed: moment_arm_[k][j] = R(j, k)
  double arm_term_[kArmTerms][array_size(kTendons)][array_size(N)] = {};  // arm_terms[c](j, k) at [c][k][j]
  bool pose_dependent_ = false;
  SurfaceConfig<N> surface_;
  double stick_velocity_ = 0.0;
  bool any_sheath_friction_ = false;
};

}  // namespace tendon::sim::detail
