// Example 2: distribute joint torques over the tendons of the R2 index
// finger within tension limits (Problem 1), the 1 kHz call of a torque
// controller, in float as on the firmware. Exits non-zero if anything is
// off, so CI runs it.
#include <cstdio>
#include <limits>

#include <tendon/tendon.hpp>

int main() {
  const auto map = tendon::presets::r2_index<float>();
  if (!map) return 1;
  // Limits of section 5.2: 8.9 N keeps the tendons taut, 178 N protects them.
  tendon::LimitsStatus limits_status = tendon::LimitsStatus::ok;
  // TdaSettings{}: the exact solver, the default.
  const auto tda = tendon::TensionDistribution3f::create(*map, {8.9f, 178.0f}, tendon::TdaSettings{}, &limits_status);
  if (!tda) {
    std::printf("limits refused: %s\n", tendon::to_string(limits_status));
    return 1;
  }
  tendon::TensionDistribution3f::Result r;  // caller-owned, reused every cycle
  int failures = 0;
  const Eigen::Vector3f requests[] = {
      {0.05f, 0.20f, -0.03f},  // well inside what the finger can do: alpha = 1
      {1.0f, 4.0f, 1.0f},      // beyond it: scaled down along its own direction
  };
  for (const Eigen::Vector3f& tau : requests) {
    const tendon::SolveStatus st = tda->solve(tau, r);
    const Eigen::Vector3f applied = map->joint_torques(r.f);
    std::printf("tau* = [%.2f %.2f %.2f] N*m -> %s, alpha = %.4f, t = %.2f N\n", tau(0), tau(1), tau(2),
                tendon::to_string(st), r.alpha, r.t);
    std::printf("  f = [%.2f %.2f %.2f %.2f] N, R f = [%.3f %.3f %.3f] N*m\n", r.f(0), r.f(1), r.f(2), r.f(3),
                applied(0), applied(1), applied(2));
    if (r.f.minCoeff() < 8.9f || r.f.maxCoeff() > 178.0f) ++failures;
    if ((applied - r.alpha * tau).norm() > 1e-4f) ++failures;
  }
  // A NaN from a broken sensor chain gets a defined, safe answer.
  const tendon::SolveStatus st = tda->solve(Eigen::Vector3f(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f), r);
  std::printf("tau* = NaN -> %s, alpha = %.1f, f = [%.2f %.2f %.2f %.2f] N\n", tendon::to_string(st), r.alpha, r.f(0),
              r.f(1), r.f(2), r.f(3));
  if (st != tendon::SolveStatus::invalid_input || r.alpha != 0.0f) ++failures;
  return failures == 0 ? 0 : 1;
}
