#pragma once
/// \file
/// Every status of the library and its name. Errors are values, never
/// exceptions. Configuration errors (MapStatus, LimitsStatus,
/// ControllerConfigStatus, and SetupStatus that gathers them), returned once
/// by a create(), and the inputs of
/// the start-up gain design (GainDesignStatus) are kept apart
/// from the per-cycle outcomes of a solve (SolveStatus) or a controller
/// tick (ControlStatus), each returned by its call and stored nowhere else.

namespace tendon {

/// Why a tendon map was accepted or refused (section 4).
enum class MapStatus {
  ok,                       ///< full row rank, null space all-positive
  not_finite,               ///< R holds a NaN or an infinity
  rank_deficient,           ///< R is not full row rank
  not_tendon_controllable,  ///< the null space of R has no all-positive vector
  out_of_range,  ///< R R^T leaves the normal range of Scalar (radii beyond ~1e±154 m in double, ~1e±19 m in float)
};

/// Why a pair of tension limits was accepted or refused for a map.
enum class LimitsStatus {
  ok,                     ///< finite, 0 <= f_min < f_max, and (15) holds
  not_finite,             ///< f_min or f_max not finite, or f_max so large that f_max / w_i would overflow
  negative_f_min,         ///< f_min < 0: a tendon cannot push
  f_min_not_below_f_max,  ///< f_min >= f_max
  breaks_condition_15,    ///< f_max / f_min < max w_i / w_j (15): some torque direction has no solution
};

/// Outcome of one solve of Problem 1.
enum class SolveStatus {
  ok,      ///< alpha = 1, every bound met, t least
  scaled,  ///< alpha < 1 and greatest, every bound met
  capped,  ///< the paper's iteration cap (or the simplex's pivot bound) was reached with a bound violated: f is the
           ///< last iterate
  invalid_input,  ///< tau* (or R^+ tau*) not finite: the safe output alpha = 0, min f = f_min
};

/// Why a controller configuration was refused. Each gain that a law needs
/// positive to hold its tensions has its own status.
enum class ControllerConfigStatus {
  ok,
  not_finite,                ///< a gain or setting is NaN or infinite
  kp_not_positive,           ///< a torque (joint space) or tension (tendon space) gain k_p <= 0: that loop would be off
  kp_internal_not_positive,  ///< joint space: k_pi <= 0, nothing would hold the internal tension
  negative_gain,             ///< k_d, K, k_i, the lock gain, the slack-guard gain or a sheath friction below zero
  bad_voltage_limit,         ///< u_max <= 0, or drive_limit or back_emf < 0
  bad_period,                ///< dt <= 0
  /// A reading limit, the fault decay time or the sheath's direction band
  /// <= 0, or an integral limit or the sheath's slide velocity < 0.
  bad_fault_limits,
  floor_offset_refused,  ///< the tension floor's f_min + offset leaves limits the TDA refuses (create() only)
};

/// Why design_gains() refused its inputs (gain_design.hpp), the first bad
/// one in this order.
enum class GainDesignStatus {
  ok,
  not_finite,                     ///< an actuator, stiffness or target value is NaN or infinite
  dc_gain_not_positive,           ///< G(0) <= 0
  tendon_stiffness_not_positive,  ///< k_t <= 0
  mechanical_pole_not_positive,   ///< the actuator's slow pole <= 0
  electrical_pole_negative,       ///< the actuator's fast pole < 0 (0 means unknown)
  stiffness_not_positive,         ///< some K_j <= 0
  pole_not_positive,              ///< some wanted joint pole <= 0
  internal_pole_negative,         ///< the wanted internal-tension pole < 0 (0 means k_pi = the tendon-space k_p)
  kd_negative,                    ///< k_d < 0 (0 means G(0)^-1)
  sample_rate_not_positive,       ///< sample rate <= 0
  margin_not_positive,         ///< loop separation, mechanical margin, largest pole x dt or integrator separation <= 0
  integrator_torque_negative,  ///< the torque error the integrator is to cancel < 0 (0 means no integrator)
  out_of_range,                ///< a gain or pole of the design overflows Scalar or underflows to zero
};

/// Outcome of one controller tick.
enum class ControlStatus {
  ok,               ///< torque met in full (alpha = 1)
  scaled,           ///< the TDA scaled the torque (alpha < 1)
  capped,           ///< the paper TDA hit its cap: the law drives to its last iterate clamped into [f_min, f_max]
  sensor_fault,     ///< a reading was not finite or out of range: fault hold (docs/faults.md)
  reference_fault,  ///< the reference was not finite or out of range, or the TDA refused tau_d: fault hold
  pose_fault,       ///< the moment arms at the measured pose are refused (not controllable, or (15) fails): fault hold
};

/// Name of a status (static storage, never null).
constexpr const char* to_string(MapStatus s) noexcept {
  switch (s) {
    case MapStatus::ok: return "ok";
    case MapStatus::not_finite: return "not_finite";
    case MapStatus::rank_deficient: return "rank_deficient";
    case MapStatus::not_tendon_controllable: return "not_tendon_controllable";
    case MapStatus::out_of_range: return "out_of_range";
  }
  return "unknown";
}

/// \copydoc to_string(MapStatus)
constexpr const char* to_string(LimitsStatus s) noexcept {
  switch (s) {
    case LimitsStatus::ok: return "ok";
    case LimitsStatus::not_finite: return "not_finite";
    case LimitsStatus::negative_f_min: return "negative_f_min";
    case LimitsStatus::f_min_not_below_f_max: return "f_min_not_below_f_max";
    case LimitsStatus::breaks_condition_15: return "breaks_condition_15";
  }
  return "unknown";
}

/// \copydoc to_string(MapStatus)
constexpr const char* to_string(SolveStatus s) noexcept {
  switch (s) {
    case SolveStatus::ok: return "ok";
    case SolveStatus::scaled: return "scaled";
    case SolveStatus::capped: return "capped";
    case SolveStatus::invalid_input: return "invalid_input";
  }
  return "unknown";
}

/// \copydoc to_string(MapStatus)
constexpr const char* to_string(ControllerConfigStatus s) noexcept {
  switch (s) {
    case ControllerConfigStatus::ok: return "ok";
    case ControllerConfigStatus::not_finite: return "not_finite";
    case ControllerConfigStatus::kp_not_positive: return "kp_not_positive";
    case ControllerConfigStatus::kp_internal_not_positive: return "kp_internal_not_positive";
    case ControllerConfigStatus::negative_gain: return "negative_gain";
    case ControllerConfigStatus::bad_voltage_limit: return "bad_voltage_limit";
    case ControllerConfigStatus::bad_period: return "bad_period";
    case ControllerConfigStatus::bad_fault_limits: return "bad_fault_limits";
    case ControllerConfigStatus::floor_offset_refused: return "floor_offset_refused";
  }
  return "unknown";
}

/// \copydoc to_string(MapStatus)
constexpr const char* to_string(GainDesignStatus s) noexcept {
  switch (s) {
    case GainDesignStatus::ok: return "ok";
    case GainDesignStatus::not_finite: return "not_finite";
    case GainDesignStatus::dc_gain_not_positive: return "dc_gain_not_positive";
    case GainDesignStatus::tendon_stiffness_not_positive: return "tendon_stiffness_not_positive";
    case GainDesignStatus::mechanical_pole_not_positive: return "mechanical_pole_not_positive";
    case GainDesignStatus::electrical_pole_negative: return "electrical_pole_negative";
    case GainDesignStatus::stiffness_not_positive: return "stiffness_not_positive";
    case GainDesignStatus::pole_not_positive: return "pole_not_positive";
    case GainDesignStatus::internal_pole_negative: return "internal_pole_negative";
    case GainDesignStatus::kd_negative: return "kd_negative";
    case GainDesignStatus::integrator_torque_negative: return "integrator_torque_negative";
    case GainDesignStatus::sample_rate_not_positive: return "sample_rate_not_positive";
    case GainDesignStatus::margin_not_positive: return "margin_not_positive";
    case GainDesignStatus::out_of_range: return "out_of_range";
  }
  return "unknown";
}

/// \copydoc to_string(MapStatus)
constexpr const char* to_string(ControlStatus s) noexcept {
  switch (s) {
    case ControlStatus::ok: return "ok";
    case ControlStatus::scaled: return "scaled";
    case ControlStatus::capped: return "capped";
    case ControlStatus::sensor_fault: return "sensor_fault";
    case ControlStatus::reference_fault: return "reference_fault";
    case ControlStatus::pose_fault: return "pose_fault";
  }
  return "unknown";
}

/// Why a Controller::create() from a map (or R) and tension limits refused:
/// each stage's status, the first non-ok one the stage that refused (the
/// later ones stay ok, not reached).
struct SetupStatus {
  MapStatus map = MapStatus::ok;                               ///< the map (from R only)
  LimitsStatus limits = LimitsStatus::ok;                      ///< the tension limits for the map
  ControllerConfigStatus config = ControllerConfigStatus::ok;  ///< the controller's configuration

  constexpr bool ok() const noexcept {
    return map == MapStatus::ok && limits == LimitsStatus::ok && config == ControllerConfigStatus::ok;
  }
};

/// The name of the first stage's status that is not ok ("ok" when none is).
constexpr const char* to_string(const SetupStatus& s) noexcept {
  if (s.map != MapStatus::ok) return to_string(s.map);
  if (s.limits != LimitsStatus::ok) return to_string(s.limits);
  return to_string(s.config);
}

}  // namespace tendon
