#include "tendon/experiments/shapes.hpp"

#include <cstdio>
#include <map>

namespace tendon::experiments {

static_assert(kMaxJoints == 6, "src/CMakeLists.txt generates shapes_<N>.cpp for N = 1..6");

std::map<std::string, tendon::Algorithm> algorithms() {
  std::map<std::string, tendon::Algorithm> m;
  for (tendon::Algorithm a : {tendon::Algorithm::exact, tendon::Algorithm::paper, tendon::Algorithm::simplex})
    m[tendon::to_string(a)] = a;
  return m;
}

std::string describe_limits_fault(tendon::LimitsStatus status, double f_min, double f_max, double w_ratio) {
  char buf[400];
  switch (status) {
    case tendon::LimitsStatus::not_finite:
      std::snprintf(buf, sizeof buf, "tension limits refused (not_finite): --fmin and --fmax must be finite numbers");
      break;
    case tendon::LimitsStatus::negative_f_min:
      std::snprintf(buf, sizeof buf,
                    "tension limits refused (negative_f_min): --fmin must be at least 0 N (a tendon cannot push), "
                    "got %g N",
                    f_min);
      break;
    case tendon::LimitsStatus::f_min_not_below_f_max:
      std::snprintf(buf, sizeof buf,
                    "tension limits refused (f_min_not_below_f_max): --fmin (%g N) must be below --fmax (%g N)", f_min,
                    f_max);
      break;
    case tendon::LimitsStatus::breaks_condition_15:
      std::snprintf(buf, sizeof buf,
                    "tension limits refused (breaks_condition_15): condition (15) needs f_max / f_min >= "
                    "max w_i / w_j = %.6g for this map; with --fmin %g N the smallest allowed --fmax is %.6g N, "
                    "got %g N",
                    w_ratio, f_min, f_min * w_ratio, f_max);
      break;
    case tendon::LimitsStatus::ok: std::snprintf(buf, sizeof buf, "tension limits accepted"); break;
  }
  return buf;
}

MapFacts map_facts(const MapSource& src) {
  return with_joints(src.n(), [&](auto n) { return Shape<decltype(n)::value>::facts(src); });
}

void require_map_and_limits(const MapSource& src, double f_min, double f_max) {
  with_joints(src.n(), [&](auto n) { Shape<decltype(n)::value>::require_limits(src, f_min, f_max); });
}

std::unique_ptr<TdaRunner> make_tda(const MapSource& src, double f_min, double f_max, tendon::TdaSettings settings) {
  return with_joints(src.n(), [&](auto n) { return Shape<decltype(n)::value>::tda(src, f_min, f_max, settings); });
}

GridStats run_grid(const MapSource& src, double f_min, double f_max, tendon::TdaSettings settings,
                   const std::vector<double>& values, long long points, double tolerance, const std::string& label,
                   bool progress_tty) {
  return with_joints(src.n(), [&](auto n) {
    return Shape<decltype(n)::value>::grid(src, f_min, f_max, settings, values, points, tolerance, label, progress_tty);
  });
}

DesignResult design_gains(const DesignInput& in) {
  return with_joints(static_cast<int>(in.R.rows()), [&](auto n) { return Shape<decltype(n)::value>::design(in); });
}

}  // namespace tendon::experiments
