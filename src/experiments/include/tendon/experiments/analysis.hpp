#pragma once
// Closed-loop analysis of sections 6.2 and 7.2 and the step-response
// metrics the experiments report (host only).

#include <string>
#include <vector>

#include <Eigen/Core>

namespace tendon::experiments {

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

/// The loop gain of one law, as the analysis reads it: for the joint-space
/// law (30) the joint block of K_p, diag(k_pj), one gain per joint
/// [V/(N·m^2)]; for the tendon-space law (21) the one tension gain k_p [V/N].
struct LawGain {
  Law law = Law::joint_space;
  Eigen::VectorXd kp_joint;  // joint space: k_pj, one per joint [V/(N·m^2)]
  double kp_tendon = 0;      // tendon space: k_p [V/N]
};

/// The joint-space law with K_p's joint block diag(kp) [V/(N·m^2)].
LawGain joint_space_gain(const Eigen::VectorXd& kp);
/// The joint-space law with the same k_p on each of n joints [V/(N·m^2)].
LawGain joint_space_gain(int n, double kp);
/// The tendon-space law with tension gain kp [V/N].
LawGain tendon_space_gain(double kp);

/// The gains one rule gives both laws.
struct GainChoice {
  Eigen::VectorXd kp_joint;  // joint-space k_pj, one per joint [V/(N·m^2)]
  double kp_internal = 0;    // joint-space k_pi [V/N]
  double kp_tendon = 0;      // tendon-space k_p [V/N]
  double fastest_pole = 0;   // [rad/s], equal for both laws by the rule
  double tension_pole = 0;   // [rad/s], k_t k_p / (G(0)^-1 + k_d) of the tension / internal loop
  std::string rule;          // the rule in words

  LawGain joint_gain() const { return joint_space_gain(kp_joint); }
  LawGain tendon_gain() const { return tendon_space_gain(kp_tendon); }
};

/// How both laws' gains are chosen from one number. Both get the same k_d
/// and K; the joint-space internal gain k_pi always equals the tendon-space
/// k_p (internal-tension loop as fast as the tendon tension loop).
enum class GainRule {
  /// each law's k_p puts the fastest joint pole of its analytic closed loop,
  /// (27) or (35), at the given value [rad/s]; joint space uses one k_p for
  /// every joint
  fastest_pole,
  /// the largest eigenvalue of the tension-feedback matrix is the same:
  /// tendon space k_p I, joint space P^T K_p P (since tau_bar - tau_bar_d =
  /// P (f - f_d)), so k_p,joint = k_p,tendon / lambda_max(R R^T) on every
  /// joint; the value is the tendon tension-loop pole k_t k_p / (G(0)^-1 +
  /// k_d) [rad/s]
  tension_gain,
  /// joint space: each joint's own k_pj puts its pole of (35) at the given
  /// value [rad/s] (joint_poles_at()); tendon space, whose single k_p cannot
  /// place the poles of (27) apart: as fastest_pole
  every_joint_pole,
};
const char* rule_name(GainRule r);

GainChoice choose_gains(const LoopModel& m, GainRule rule, double value);

/// The joint-space gains that put every joint's pole of (35) at `pole`
/// [rad/s]: k_pj = pole (G(0)^-1 + k_d) / K_j [V/(N·m^2)].
Eigen::VectorXd joint_poles_at(const LoopModel& m, double pole);

/// A of the analytic first-order closed loop q' = -A (q - q_d) [1/s]:
/// (35): A = K~ = diag(k_pj K_j) / (G(0)^-1 + k_d), decoupled;
/// (27): A = (R R^T)^-1 K~ with K~ = k_p K / (G(0)^-1 + k_d).
Eigen::MatrixXd system_matrix(const LoopModel& m, const LawGain& gain);

/// Closed-loop joint poles [rad/s] of the analytic model of a law, the
/// eigenvalues of system_matrix(), in ascending order.
Eigen::VectorXd analytic_poles(const LoopModel& m, const LawGain& gain);

/// Analytic step response q(t) of (27) or (35) from q0 towards q_d:
/// q(t) = q_d + exp(-A t) (q0 - q_d), A = system_matrix().
Eigen::VectorXd analytic_response(const LoopModel& m, const LawGain& gain, const Eigen::VectorXd& q0,
                                  const Eigen::VectorXd& q_d, double t);

/// 2% settling time of joint j in the analytic step response from q0 to
/// q_d, over an unbounded horizon (sampled every millisecond up to 120 s;
/// -1 if it has not settled by then) [s].
double analytic_settling_time(const LoopModel& m, const LawGain& gain, const Eigen::VectorXd& q0,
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

}  // namespace tendon::experiments
