#pragma once
// Identification of a finger from its own log (`tendon-sim identify`,
// docs/identify.md): each tendon's moment arms as polynomials in the joint
// angles, its stiffness and its offset, from the tendon kinematics
//   x_i = c_i + f_i / k_i + sum_j integral_0^{q_j} R_ji(s) ds,
// linear in c_i, 1/k_i and the polynomials' coefficients, so one least-
// squares fit per tendon over its taut samples. Not real-time: it allocates.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tendon/experiments/experiments.hpp"
#include "tendon/experiments/finger.hpp"

namespace tendon::experiments {

/// A log as identify() reads it: one row per sample, NaN rows dropped.
struct IdentifyLog {
  std::string source;
  std::vector<std::string> joints;  // the prior's names, else q0, q1, ...
  Eigen::VectorXd t;                // [s]
  Eigen::MatrixXd q;                // samples x n [rad]
  Eigen::MatrixXd x;                // samples x (n + 1), actuator travel [m]
  Eigen::MatrixXd f;                // samples x (n + 1), load cells [N]
  Eigen::MatrixXd u;                // samples x (n + 1) [V], or empty when the log has no u columns
  int rows_read = 0;                // data rows in the file
  int nan_rows = 0;                 // rows dropped for a NaN or an empty field in a column used
};

/// Reads FILE.csv: a header naming t, q0..q{n-1}, x0..x{n}, f0..f{n} and
/// optionally u0..u{n} (other columns ignored). `n` < 0: from the q columns.
/// Error naming the file and the column or row for a missing column, a
/// column of the wrong count or a time that goes backwards.
IdentifyLog read_identify_log(const std::string& path, int n = -1);

struct IdentifySettings {
  int max_order = kMaxArmOrder;  // highest power of q_j tried per moment arm (the order is chosen by held-out error)
  /// The finger the log is of, if known: its zero moment arms stay zero
  /// and its other keys go into the fitted file.
  std::optional<FingerSpec> prior;
  /// A sample with a tendon's load cell below this reads it slack [N];
  /// negative: max(0.5 N, 5 times the noise the log's lowest readings show).
  double slack_below = -1.0;
  double min_joint_travel_deg = 2.0;  // a joint that moves less over the log is refused
};

/// One moment arm R_ji(q_j) = sum_p coefficients[p] q_j^p [m].
struct ArmFit {
  std::vector<double> coefficients;    // lowest power first; empty: zero (the prior's zero, or not told from zero)
  std::vector<double> standard_error;  // of each coefficient
  Eigen::MatrixXd covariance;          // of the coefficients
  bool zero_in_prior = false;
  double value(double q) const;      // R_ji(q) [m]
  double std_error(double q) const;  // its standard error at q, from the covariance [m]
};

/// One tendon's fit.
struct TendonFit {
  std::vector<ArmFit> arms;                // one per joint
  int order = 0;                           // highest power chosen (held-out error)
  std::vector<double> held_out_rms;        // per order tried, 0..max_order [m]
  double stiffness = 0, stiffness_se = 0;  // k_i [N/m]
  double offset = 0, offset_se = 0;        // c_i [m]
  double residual_rms = 0;                 // [m]
  double condition = 0;                    // of the regression (columns scaled to unit norm)
  int samples = 0;                         // taut samples used
  int slack_samples = 0;                   // excluded as slack
  Eigen::VectorXd residual;                // x_i minus the fit, per log sample; NaN where left out [m]
  // With u columns: u_i = r_i f_i + xdot_i / G_i(0) + m_i xddot_i, on the taut samples.
  bool actuator_fitted = false;
  double stall_voltage = 0, stall_voltage_se = 0;  // r_i [V/N]
  double dc_gain = 0, dc_gain_se = 0;              // G_i(0) [m/(s·V)]
};

struct IdentifyResult {
  int n = 0;
  std::vector<TendonFit> tendons;
  Eigen::VectorXd q_min, q_max;  // the logged range [rad]
  double slack_below = 0;        // the threshold used [N]
  int samples = 0, nan_rows = 0;
  /// The fitted moment arms at q (the polynomials), n x (n + 1) [m].
  Eigen::MatrixXd R_at(const Eigen::VectorXd& q) const;
};

/// Fits the log; Error naming the joint or tendon where it cannot identify.
IdentifyResult identify(const IdentifyLog& log, const IdentifySettings& settings);

/// A reference to follow, tick by tick (`tendon-sim excite` writes one,
/// `step --reference` runs it): joint targets for the stiffness law (22)
/// and an internal tension along w on top of the TDA's
/// (ControllerReference::internal_tension), linear between samples, held
/// after the last.
struct ReferencePlan {
  std::string source;
  Eigen::VectorXd t;        // [s], from 0, increasing
  Eigen::MatrixXd q;        // samples x n, q_d [rad]
  Eigen::VectorXd tension;  // [N], one per sample; empty: none
  double duration() const { return t.size() ? t(t.size() - 1) : 0.0; }
  Eigen::VectorXd q_at(double time) const;
  double tension_at(double time) const;
};

/// Reads a plan: CSV with a header t, q0..q{n-1} [rad] and optionally
/// `tension` [N]. Error naming the file and the column or line.
ReferencePlan read_plan(const std::string& path, int n);
void write_plan(const ReferencePlan& plan, const std::string& path);

/// A plan that sweeps every joint over its range (the finger's limits, 10%
/// in from each end) on its own slow sinusoid, the frequencies far apart so
/// that no two joints move together, while the internal tension rises and
/// falls on another (up to a quarter of the room below f_max), `rate_hz`
/// samples a second.
ReferencePlan excitation_plan(const FingerSpec& f, double duration, double f_min, double f_max, double rate_hz = 100.0);

/// One tick of a plan's run, as a log holds it.
struct PlanRow {
  double t = 0;
  Eigen::VectorXd q, q_ref;     // the joint encoders' reading, the plan's q_d [rad]
  Eigen::VectorXd x;            // the actuators' position reading [m]
  Eigen::VectorXd f, f_true;    // the load cells' reading, the true tension [N]
  Eigen::VectorXd u;            // [V]
  double internal_tension = 0;  // the plan's [N]
};

struct PlanRun {
  std::vector<PlanRow> rows;
  double true_tension_min = 0, true_tension_max = 0;  // [N]
  double f_min = 0, f_max = 0;                        // the limits the run had [N]
  int fault_ticks = 0;                                // ticks the controller held
};

/// Runs `plan` on the finger of `st` (its plant, law, floor, feedforward and
/// sensors; duration the plan's).
PlanRun run_plan(const StepSettings& st, const ReferencePlan& plan);
template <int N>
PlanRun run_plan_n(const StepSettings& st, const ReferencePlan& plan);

/// The log of a plan's run: t, q0.., qref0.., x0.., f0.., ftrue0.., u0.., tension.
void write_plan_log(const PlanRun& run, const std::string& path);

}  // namespace tendon::experiments
