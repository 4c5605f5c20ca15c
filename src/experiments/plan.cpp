// Reference plans: reading, writing, the excitation that identification
// needs, and their run's log (identify.hpp).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "experiment_joints.hpp"  // generated
#include "tendon/experiments/csv.hpp"
#include "tendon/experiments/error.hpp"
#include "tendon/experiments/identify.hpp"

namespace tendon::experiments {

namespace {

// The sample at or before `time` and the fraction towards the next.
std::pair<Eigen::Index, double> locate(const Eigen::VectorXd& t, double time) {
  const Eigen::Index m = t.size();
  if (m == 0 || time <= t(0)) return {0, 0.0};
  if (time >= t(m - 1)) return {m - 1, 0.0};
  const double* begin = t.data();
  const auto k = static_cast<Eigen::Index>(std::upper_bound(begin, begin + m, time) - begin) - 1;
  const double span = t(k + 1) - t(k);
  return {k, span > 0 ? (time - t(k)) / span : 0.0};
}

}  // namespace

Eigen::VectorXd ReferencePlan::q_at(double time) const {
  const auto [k, a] = locate(t, time);
  if (a == 0.0) return q.row(k).transpose();
  return ((1.0 - a) * q.row(k) + a * q.row(k + 1)).transpose();
}

double ReferencePlan::tension_at(double time) const {
  if (tension.size() == 0) return 0.0;
  const auto [k, a] = locate(t, time);
  return a == 0.0 ? tension(k) : (1.0 - a) * tension(k) + a * tension(k + 1);
}

ReferencePlan read_plan(const std::string& path, int n) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read the reference plan");
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": empty (a CSV plan with a header: t, q0.., tension)");
  const std::vector<std::string> header = split_csv_line(line);
  std::map<std::string, std::size_t> at;
  for (std::size_t c = 0; c < header.size(); ++c) at[header[c]] = c;
  std::vector<std::string> need{"t"};
  for (int j = 0; j < n; ++j) need.push_back("q" + std::to_string(j));
  for (const std::string& c : need)
    if (at.count(c) == 0)
      throw Error(path + ": missing column " + c + " (a plan for " + std::to_string(n) + " joints has t, q0..q" +
                  std::to_string(n - 1) + " [rad] and optionally tension [N])");
  const bool has_tension = at.count("tension") != 0;
  std::vector<std::vector<double>> rows;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> cells = split_csv_line(line);
    std::vector<double> v;
    auto read = [&](const std::string& name) {
      const std::size_t c = at[name];
      char* end = nullptr;
      const std::string s = c < cells.size() ? cells[c] : std::string();
      const double d = std::strtod(s.c_str(), &end);
      if (s.empty() || *end != '\0' || !std::isfinite(d))
        throw Error(path + ": line " + std::to_string(line_no) + ": column " + name + ": expected a number, got '" + s +
                    "'");
      return d;
    };
    for (const std::string& c : need) v.push_back(read(c));
    if (has_tension) {
      v.push_back(read("tension"));
      if (v.back() < 0)
        throw Error(path + ": line " + std::to_string(line_no) + ": column tension: negative (" +
                    std::to_string(v.back()) + " N); the internal tension is added along w");
    }
    if (!rows.empty() && !(v[0] > rows.back()[0]))
      throw Error(path + ": line " + std::to_string(line_no) + ": the time does not increase (t = " +
                  std::to_string(v[0]) + " s after " + std::to_string(rows.back()[0]) + " s)");
    rows.push_back(std::move(v));
  }
  if (rows.size() < 2) throw Error(path + ": fewer than two samples");
  ReferencePlan p;
  p.source = path;
  const auto m = static_cast<Eigen::Index>(rows.size());
  p.t.resize(m);
  p.q.resize(m, n);
  if (has_tension) p.tension.resize(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    const auto& v = rows[static_cast<std::size_t>(k)];
    p.t(k) = v[0];
    for (int j = 0; j < n; ++j) p.q(k, j) = v[static_cast<std::size_t>(j) + 1];
    if (has_tension) p.tension(k) = v.back();
  }
  return p;
}

void write_plan(const ReferencePlan& plan, const std::string& path) {
  const int n = static_cast<int>(plan.q.cols());
  CsvWriter csv(path, 9);
  if (plan.tension.size() > 0) {
    csv.row("t", indexed("q", n), "tension");
    for (Eigen::Index k = 0; k < plan.t.size(); ++k)
      csv.row(plan.t(k), Eigen::VectorXd(plan.q.row(k).transpose()), plan.tension(k));
  } else {
    csv.row("t", indexed("q", n));
    for (Eigen::Index k = 0; k < plan.t.size(); ++k) csv.row(plan.t(k), Eigen::VectorXd(plan.q.row(k).transpose()));
  }
}

ReferencePlan excitation_plan(const FingerSpec& f, double duration, double f_min, double f_max, double rate_hz) {
  const int n = f.n();
  if (!(duration > 0)) throw Error("excite: the duration must be positive");
  ReferencePlan p;
  p.source = "excite";
  const auto m = static_cast<Eigen::Index>(duration * rate_hz + 0.5) + 1;
  p.t.resize(m);
  p.q.resize(m, n);
  p.tension.resize(m);
  // Joint j's period: 1.0, 1.6, 2.3, ... times the base (the ratios far
  // from simple fractions), the base so that the slowest joint makes two
  // sweeps in the duration; the internal tension's period between them.
  const double slowest = duration / 2.0;
  const double room = std::max(0.0, 0.25 * (f_max - f_min));
  for (Eigen::Index k = 0; k < m; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    p.t(k) = t;
    // Ramped in and out over 2 s so that the finger starts and ends at rest.
    const double ramp = std::min({1.0, t / 2.0, std::max(0.0, (duration - t) / 2.0)});
    for (int j = 0; j < n; ++j) {
      const double lo = f.q_min_deg(j) * M_PI / 180.0, hi = f.q_max_deg(j) * M_PI / 180.0;
      const double mid = 0.5 * (lo + hi), half = 0.4 * (hi - lo);
      const double period = slowest / (1.0 + 0.62 * j);
      // From the middle of the range of a joint whose range includes 0 it starts at 0.
      const double centre = std::clamp(0.0, lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo));
      const double target = mid + half * std::sin(2.0 * M_PI * t / period);
      p.q(k, j) = centre + ramp * (target - centre);
    }
    p.tension(k) = ramp * room * 0.5 * (1.0 - std::cos(2.0 * M_PI * t / (slowest / 2.7)));
  }
  return p;
}

PlanRun run_plan(const StepSettings& settings, const ReferencePlan& plan) {
  StepSettings st = settings;
  resolve_step_settings(st, "step --reference");
  const int n = st.finger.n();
  if (plan.q.cols() != n)
    throw Error(plan.source + ": a plan for " + std::to_string(plan.q.cols()) + " joints, the finger has " +
                std::to_string(n));
  return with_joints(n, [&](auto k) -> PlanRun {
    constexpr int kN = decltype(k)::value;
    if constexpr (kExperimentJoints[kN]) {
      return run_plan_n<kN>(st, plan);
    } else {
      throw Error("step: this build compiles the step for " + std::string(kExperimentJointList) + " joints only");
    }
  });
}

void write_plan_log(const PlanRun& run, const std::string& path) {
  if (run.rows.empty()) throw Error(path + ": the run has no ticks");
  const int n = static_cast<int>(run.rows.front().q.size());
  CsvWriter csv(path, 9);
  csv.row("t", indexed("q", n), indexed("qref", n), indexed("x", n + 1), indexed("f", n + 1), indexed("ftrue", n + 1),
          indexed("u", n + 1), "tension");
  for (const PlanRow& r : run.rows) csv.row(r.t, r.q, r.q_ref, r.x, r.f, r.f_true, r.u, r.internal_tension);
}

}  // namespace tendon::experiments
