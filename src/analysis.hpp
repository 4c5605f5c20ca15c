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

/// How both laws' gains are chosen from one number. Both get the same k_d
/// and K; the joint-space internal gain k_pi always equals the tendon-space
/// k_p (internal-tension loop as fast as the tendon tension loop).
enum class GainRule {
  /// each law's k_p puts the fastest joint pole of its analytic closed loop,
  /// (27) or (35), at the given value [rad/s]
  fastest_pole,
  /// the largest eigenvalue of the tension-feedback matrix is the same:
  /// tendon space k_p I, joint space P^T K_p P (since tau_bar - tau_bar_d =
  /// P (f - f_d)), so k_p,joint = k_p,tendon / lambda_max(R R^T); the value
  /// is the tendon tension-loop pole k_t k_p / (G(0)^-1 + k_d) [rad/s]
  tension_gain,
};
const char* rule_name(GainRule r);

GainChoice choose_gains(const LoopModel& m, GainRule rule, double value);

/// Closed-loop joint poles [rad/s] of the analytic model of a law:
/// (35): K~_ii; (27): eigenvalues of (R R^T)^-1 K~, K~ = k_p K / (G(0)^-1 + k_d).
Eigen::VectorXd analytic_poles(const LoopModel& m, Law law, double kp);

/// Analytic step response q(t) of (27) or (35) from q0 towards q_d:
/// q(t) = q_d + exp(-A t) (q0 - q_d), A = (R R^T)^-1 K~ or K~.
Eigen::VectorXd analytic_response(const LoopModel& m, Law law, double kp, const Eigen::VectorXd& q0,
                                  const Eigen::VectorXd& q_d, double t);

/// 2% settling time of joint j in the analytic step response from q0 to
/// q_d, over an unbounded horizon (sampled every millisecond up to 120 s;
/// -1 if it has not settled by then) [s].
double analytic_settling_time(const LoopModel& m, Law law, double kp, const Eigen::VectorXd& q0,
                              const Eigen::VectorXd& q_d, int j);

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
