#pragma once
// Closed-loop analysis of sections 6.2 and 7.2 and the step-response
// metrics the experiments report (host only).

#include <string>
#include <vector>

#include <Eigen/Core>

namespace tendon_cli {

enum class Law { joint_space, tendon_space };
const char* law_name(Law law);

/// Model constants the analysis needs.
struct LoopModel {
  Eigen::MatrixXd R;            // [m]
  Eigen::VectorXd K;            // stiffness diagonal [N·m/rad]
  double tendon_stiffness = 0;  // k_t [N/m]
  double dc_gain = 0;           // G(0) [m/s/V]
  double kd = 0;                // [V·s/m]
};

/// The gains one rule gives both laws.
struct GainChoice {
  double kp_joint = 0;       // joint-space k_p [V/(N·m^2)]
  double kp_internal = 0;    // joint-space k_pi [V/N]
  double kp_tendon = 0;      // tendon-space k_p [V/N]
  double fastest_pole = 0;   // [rad/s], equal for both laws by the rule
  double tension_pole = 0;   // [rad/s], k_t k_p / (G(0)^-1 + k_d) of the tension / internal loop
  std::string rule;          // the rule in words
};

/// The gain rule: both laws get the same k_d and K, and k_p such that the
/// fastest joint pole of their analytic closed loops, (27) and (35), is
/// fastest_pole; the joint-space internal gain k_pi equals the tendon-space
/// k_p, so the internal-tension loop is as fast as the tendon tension loop.
GainChoice choose_gains(const LoopModel& m, double fastest_pole);

/// Closed-loop joint poles [rad/s] of the analytic model of a law:
/// (35): K~_ii; (27): eigenvalues of (R R^T)^-1 K~, K~ = k_p K / (G(0)^-1 + k_d).
Eigen::VectorXd analytic_poles(const LoopModel& m, Law law, double kp);

/// Analytic step response q(t) of (27) or (35) from q0 towards q_d:
/// q(t) = q_d + exp(-A t) (q0 - q_d), A = (R R^T)^-1 K~ or K~.
Eigen::VectorXd analytic_response(const LoopModel& m, Law law, double kp, const Eigen::VectorXd& q0,
                                  const Eigen::VectorXd& q_d, double t);

/// Metrics of one joint over one step segment.
struct JointStepMetrics {
  double start = 0, target = 0;  // [rad]
  double settling_time = -1;     // 2% band of the step (or of 1 deg for a zero step) [s]; -1 if never
  double overshoot = 0;          // beyond the target, in the direction of the step [rad]
  double wrong_way = 0;          // against the direction of the step, before moving on [rad]
  double max_deviation = 0;      // largest |q - start| for a zero step [rad]
};

/// Metrics of a time series q_j(t) over [t0, t1) of a step from start to target.
JointStepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& q, double t0, double t1,
                              double start, double target);

}  // namespace tendon_cli
