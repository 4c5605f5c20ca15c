#pragma once
// The map and tension-distribution commands (map, tda, tda-grid) work on any
// N in 1..kMaxJoints. Their fixed-size work is compiled once per N, in the
// shapes_<N>.cpp sources that CMake generates from shapes_n.cpp.in, and is
// reached through this run-time interface. The program's sources (options,
// JSON, text) then compile once, not once per N and per command.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <tendon/gain_design.hpp>
#include <tendon/status.hpp>
#include <tendon/tda_types.hpp>

#include "tendon/experiments/common.hpp"

namespace tendon::experiments {

/// The names --algorithm accepts (to_string()) and their algorithms.
std::map<std::string, tendon::Algorithm> algorithms();

/// One line naming the rule that limits broke; for (15) it also gives the
/// smallest f_max the map allows at this f_min.
std::string describe_limits_fault(tendon::LimitsStatus status, double f_min, double f_max, double w_ratio);

/// What follows from a valid map, as dynamic matrices.
struct MapFacts {
  int n = 0;
  Eigen::MatrixXd R, W, P, P_inverse, pseudo_inverse, RRt;
  double w_ratio = 0.0;  // max w_i / w_j, the ratio of (15)
};

/// The facts of the map; throws Error naming the fault of a refused map.
MapFacts map_facts(const MapSource& src);

/// Throws Error if the map is refused, or if the limits are refused for it
/// (naming the rule; for (15) also the smallest f_max allowed).
void require_map_and_limits(const MapSource& src, double f_min, double f_max);

/// A tension distribution of the run-time N of its map.
class TdaRunner {
 public:
  virtual ~TdaRunner() = default;
  virtual int n() const = 0;
  /// tau: n values; f: n + 1 values written. Never throws.
  virtual tendon::SolveStatus solve(const double* tau, double* f, double& alpha, double& t, int& iterations) = 0;
};

/// A solver on the map and limits (checked as require_map_and_limits does).
std::unique_ptr<TdaRunner> make_tda(const MapSource& src, double f_min, double f_max, tendon::TdaSettings settings);

/// One solver's pass over a torque grid (tda-grid).
struct GridStats {
  std::string algorithm;
  int cap = 0;  // 0: not the paper algorithm
  long long points = 0, outside = 0, scaled = 0, iterations = 0;
  int max_iterations_used = 0;
  double max_tension = 0.0, min_tension = 0.0;
  double seconds = 0.0;
};

/// Every point of the grid values^n (the last joint fastest) through one
/// solver; a tension beyond a limit by more than tolerance counts as outside.
/// Progress on stderr (a percentage when progress_tty, then one line).
GridStats run_grid(const MapSource& src, double f_min, double f_max, tendon::TdaSettings settings,
                   const std::vector<double>& values, long long points, double tolerance, const std::string& label,
                   bool progress_tty);

/// What tendon::design_gains returned for a finger (tune), as dynamic values.
struct DesignInput {
  Eigen::MatrixXd R;                       // [m]
  Eigen::VectorXd stiffness;               // K of (22) [N·m/rad]
  tendon::ActuatorModel<double> actuator;  // G(0), the poles (positive rates), k_t
  Eigen::VectorXd joint_poles;             // [rad/s]
  double internal_pole = 0.0, kd = 0.0;    // 0: the defaults of tendon::GainTargets
  double sample_rate = 1000.0;             // [Hz]
  double integrator_torque = 0.0;          // [N·m] the stiffness integrator's; 0: none (tendon::GainTargets)
  // A finger whose moment arms change with the pose: R at each pose of a
  // grid over the joint range (range_poses [rad]). The tendon-space k_p is
  // then the least the design gives over them, so that the fastest pole of
  // (27) meets its target at the worst pose and stays below it elsewhere;
  // the joint law's gains are R's (its poles of (35) and its
  // internal-tension loop do not depend on R). Empty: R alone.
  std::vector<Eigen::MatrixXd> R_range;
  std::vector<Eigen::VectorXd> range_poses;
};
struct DesignResult {
  std::string status;  // "ok" or the tendon::GainDesignStatus that refused the input
  Eigen::VectorXd joint_kp;
  double joint_kp_internal = 0.0, joint_kd = 0.0, tendon_kp = 0.0, tendon_kd = 0.0;
  Eigen::VectorXd joint_space_poles, tendon_space_poles, torque_loop_poles;  // [rad/s]
  // With R_range: the pose the tendon-space gain was designed at (the
  // worst), where tendon_space_poles are [rad]; empty: R's.
  Eigen::VectorXd tendon_design_pose;
  double internal_pole = 0.0, tension_pole = 0.0;  // [rad/s]
  // The stiffness integrator (tendon::GainDesign::stiffness, integrator_poles); ki 0: none.
  double ki = 0.0, integrator_limit = 0.0;          // [N·m/(rad·s)], [N·m]
  Eigen::VectorXd response_pole, integrator_poles;  // [rad/s]
  std::vector<std::string> warnings;                // to_string of each GainWarning raised
  // The thresholds the warnings were checked against.
  double loop_separation = 0.0, mechanical_margin = 0.0, max_pole_dt = 0.0;
};
DesignResult design_gains(const DesignInput& in);

/// The per-N implementations behind the functions above (shapes_impl.hpp;
/// instantiated once per N in the generated shapes_<N>.cpp).
template <int N>
struct Shape {
  static MapFacts facts(const MapSource& src);
  static void require_limits(const MapSource& src, double f_min, double f_max);
  static std::unique_ptr<TdaRunner> tda(const MapSource& src, double f_min, double f_max, tendon::TdaSettings settings);
  static GridStats grid(const MapSource& src, double f_min, double f_max, tendon::TdaSettings settings,
                        const std::vector<double>& values, long long points, double tolerance, const std::string& label,
                        bool progress_tty);
  static DesignResult design(const DesignInput& in);
};

extern template struct Shape<1>;
extern template struct Shape<2>;
extern template struct Shape<3>;
extern template struct Shape<4>;
extern template struct Shape<5>;
extern template struct Shape<6>;

}  // namespace tendon::experiments
