// Example 1: build the R2 index finger map and move between tendon and
// joint space. Exits non-zero if anything is off, so CI runs it.
#include <cstdio>

#include <tendon/tendon.hpp>

int main() {
  tendon::MapStatus status = tendon::MapStatus::ok;
  const auto map = tendon::TendonMap3d::create(tendon::presets::r2_index_radii<double>(), &status);
  if (!map) {
    std::printf("map refused: %s\n", tendon::to_string(status));
    return 1;
  }
  // Joint torques [N·m] and an internal tension t [N] give tendon tensions (5).
  const Eigen::Vector3d tau(0.05, 0.20, -0.03);
  const Eigen::Vector4d f = map->tensions(tau, 25.0);
  std::printf("f = [%.3f %.3f %.3f %.3f] N\n", f(0), f(1), f(2), f(3));
  // ...and back: R f = tau (1), W f = t.
  const Eigen::Vector3d back = map->joint_torques(f);
  std::printf("R f = [%.4f %.4f %.4f] N*m, W f = %.3f N\n", back(0), back(1), back(2), map->internal_tension(f));
  // Condition (15): with f_min = 8.9 N, f_max must be at least this.
  std::printf("smallest f_max for f_min = 8.9 N: %.2f N\n", map->min_f_max(8.9));
  return (back - tau).norm() < 1e-12 ? 0 : 1;
}
