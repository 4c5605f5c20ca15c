#pragma once
// The workspace of a finger: over a grid of poses of its joint range,
// whether the map is tendon-controllable and (15) holds, and the largest
// torque each joint can get in each direction with every tension in
// [f_min, f_max] (the TDA's alpha along that joint's axis). For fingers
// whose moment arms change with the pose, and for any other (their
// workspace is one map everywhere).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "tendon/experiments/finger.hpp"

namespace tendon::experiments {

struct WorkspacePose {
  Eigen::VectorXd q;  // [rad]
  bool controllable = false;
  bool condition_15 = false;  // f_max >= f_min max w_i / w_j at this pose
  double w_ratio = 0.0;       // max w_i / w_j (0 where not controllable)
  // The largest torque of joint j alone, the others held at zero torque:
  // positive (flexing) and negative (extending) [N·m]; 0 where the map or
  // (15) is refused.
  Eigen::VectorXd max_positive, max_negative;
};

struct WorkspaceReport {
  std::string finger, source;
  std::vector<std::string> joints;
  double f_min = 0.0, f_max = 0.0;   // [N]
  double grid_deg = 0.0;             // the grid's step [deg]
  std::vector<int> points;           // poses per joint
  std::vector<WorkspacePose> poses;  // the last joint fastest
  long long controllable = 0, condition_15 = 0;
  Eigen::VectorXd weakest_positive, weakest_negative;  // per joint, the least max torque over the poses [N·m]
  Eigen::VectorXd strongest_positive, strongest_negative;
};

/// The default grid step [deg]: 2 for one joint, 5 for two, 10 for three,
/// 15 beyond, so that a sweep stays under about 30,000 poses.
double default_workspace_grid(int joints);

/// The workspace of f over its joint range (finger.q_min_deg .. q_max_deg),
/// a grid of step grid_deg (the range's ends included). Error if the grid
/// holds more than 200,000 poses.
WorkspaceReport workspace(const FingerSpec& f, double grid_deg);

/// One row per pose: q0_deg.., controllable, condition_15, w_ratio,
/// max_pos0.., max_neg0.. [N·m].
void write_workspace_csv(const WorkspaceReport& r, const std::string& path);

}  // namespace tendon::experiments
