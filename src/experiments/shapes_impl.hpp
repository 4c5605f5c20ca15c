#pragma once
// The per-N work of shapes.hpp. Included only by the generated shapes_<N>.cpp,
// each of which instantiates Shape<N> for its one N.

#include <chrono>
#include <cmath>
#include <cstdio>

#include <tendon/gain_design.hpp>
#include <tendon/tendon_map.hpp>
#include <tendon/tension_distribution.hpp>

#include "tendon/experiments/shapes.hpp"

namespace tendon::experiments {

namespace shapes_detail {

template <int N>
tendon::TendonMap<N, double> map_of(const MapSource& src) {
  return build_map<tendon::TendonMap<N, double>>(src, radii_matrix<N>(src));
}

template <int N>
void require_limits(const tendon::TendonMap<N, double>& map, double f_min, double f_max) {
  const tendon::LimitsStatus st = tendon::check_limits(map, tendon::TensionLimits<double>{f_min, f_max});
  if (st != tendon::LimitsStatus::ok) throw Error(describe_limits_fault(st, f_min, f_max, map.w_ratio()));
}

template <int N>
tendon::TensionDistribution<N, double> tda_of(const MapSource& src, double f_min, double f_max,
                                              tendon::TdaSettings settings) {
  const auto map = map_of<N>(src);
  require_limits<N>(map, f_min, f_max);
  auto tda = tendon::TensionDistribution<N, double>::create(map, {f_min, f_max}, settings);
  if (!tda) throw Error("tension limits refused");
  return *tda;
}

template <int N>
class Runner final : public TdaRunner {
 public:
  explicit Runner(const tendon::TensionDistribution<N, double>& tda) : tda_(tda) {}
  int n() const override { return N; }
  tendon::SolveStatus solve(const double* tau, double* f, double& alpha, double& t, int& iterations) override {
    const Eigen::Map<const Eigen::Matrix<double, N, 1>> tau_in(tau);
    const tendon::SolveStatus status = tda_.solve(tau_in, r_);
    Eigen::Map<Eigen::Matrix<double, N + 1, 1>> f_out(f);
    f_out = r_.f;
    alpha = r_.alpha;
    t = r_.t;
    iterations = r_.iterations;
    return status;
  }

 private:
  tendon::TensionDistribution<N, double> tda_;
  typename tendon::TensionDistribution<N, double>::Result r_;
};

}  // namespace shapes_detail

template <int N>
MapFacts Shape<N>::facts(const MapSource& src) {
  const auto map = shapes_detail::map_of<N>(src);
  MapFacts m;
  m.n = N;
  m.R = map.R();
  m.W = map.W();
  m.P = map.P();
  m.P_inverse = map.P_inverse();
  m.pseudo_inverse = map.pseudo_inverse();
  m.RRt = map.RRt();
  m.w_ratio = map.w_ratio();
  return m;
}

template <int N>
void Shape<N>::require_limits(const MapSource& src, double f_min, double f_max) {
  shapes_detail::require_limits<N>(shapes_detail::map_of<N>(src), f_min, f_max);
}

template <int N>
std::unique_ptr<TdaRunner> Shape<N>::tda(const MapSource& src, double f_min, double f_max,
                                         tendon::TdaSettings settings) {
  return std::make_unique<shapes_detail::Runner<N>>(shapes_detail::tda_of<N>(src, f_min, f_max, settings));
}

template <int N>
GridStats Shape<N>::grid(const MapSource& src, double f_min, double f_max, tendon::TdaSettings settings,
                         const std::vector<double>& values, long long points, double tolerance,
                         const std::string& label, bool progress_tty) {
  using Tda = tendon::TensionDistribution<N, double>;
  const Tda tda = shapes_detail::tda_of<N>(src, f_min, f_max, settings);
  GridStats s;
  s.algorithm = tendon::to_string(settings.algorithm);
  s.cap = settings.algorithm == tendon::Algorithm::paper ? settings.max_iterations : 0;
  s.max_tension = -INFINITY;
  s.min_tension = INFINITY;
  const double lo_limit = f_min - tolerance;
  const double hi_limit = f_max + tolerance;
  const int k = static_cast<int>(values.size());
  int idx[static_cast<std::size_t>(N)] = {};
  typename Tda::JointVector tau;
  for (int j = 0; j < N; ++j) tau(j) = values[0];
  typename Tda::Result r;
  const long long report_every = points / 20 + 1;
  const auto t0 = std::chrono::steady_clock::now();
  for (long long p = 0; p < points; ++p) {
    static_cast<void>(tda.solve(tau, r));
    const double hi = r.f.maxCoeff();
    const double lo = r.f.minCoeff();
    s.outside += (hi > hi_limit || lo < lo_limit) ? 1 : 0;
    s.scaled += r.alpha < 1.0 ? 1 : 0;
    s.iterations += r.iterations;
    if (r.iterations > s.max_iterations_used) s.max_iterations_used = r.iterations;
    if (hi > s.max_tension) s.max_tension = hi;
    if (lo < s.min_tension) s.min_tension = lo;
    // Odometer over the grid: the last joint fastest.
    for (int j = N - 1; j >= 0; --j) {
      if (++idx[j] < k) {
        tau(j) = values[static_cast<std::size_t>(idx[j])];
        break;
      }
      idx[j] = 0;
      tau(j) = values[0];
    }
    if (progress_tty && (p + 1) % report_every == 0)
      std::fprintf(stderr, "\rtda-grid: %s: %3d%%", label.c_str(), static_cast<int>(100 * (p + 1) / points));
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.points = points;
  if (progress_tty) std::fprintf(stderr, "\r");
  std::fprintf(stderr, "tda-grid: %s: %lld points in %.3f s\n", label.c_str(), points, s.seconds);
  return s;
}

template <int N>
DesignResult Shape<N>::design(const DesignInput& in) {
  using Vec = Eigen::Matrix<double, N, 1>;
  const auto map = tendon::TendonMap<N, double>::create(in.R);
  DesignResult out;
  if (!map) {
    out.status = "map refused";
    return out;
  }
  const tendon::ActuatorModel<double>& act = in.actuator;
  tendon::GainTargets<N, double> targets;
  targets.joint_poles = in.joint_poles;
  targets.internal_pole = in.internal_pole;
  targets.kd = in.kd;
  targets.sample_rate = in.sample_rate;
  targets.integrator_torque = in.integrator_torque;
  tendon::GainDesign<N, double> d;
  const Vec stiffness = in.stiffness;
  const tendon::GainDesignStatus st = tendon::design_gains(*map, act, stiffness, targets, d);
  out.status = tendon::to_string(st);
  out.loop_separation = targets.loop_separation;
  out.mechanical_margin = targets.mechanical_margin;
  out.max_pole_dt = targets.max_pole_dt;
  if (st != tendon::GainDesignStatus::ok) return out;
  out.joint_kp = d.joint.kp;
  out.joint_kp_internal = d.joint.kp_internal;
  out.joint_kd = d.joint.kd;
  out.tendon_kp = d.tendon.kp;
  out.tendon_kd = d.tendon.kd;
  out.joint_space_poles = d.joint_space_poles;
  out.tendon_space_poles = d.tendon_space_poles;
  out.torque_loop_poles = d.torque_loop_poles;
  out.internal_pole = d.internal_pole;
  out.tension_pole = d.tension_pole;
  if (!in.R_range.empty()) {
    // The worst pose for the tendon-space law: the least k_p the design
    // gives over the range (its poles scale with k_p). The joint law keeps
    // q = 0's design: neither (35) nor its internal-tension loop (k_t k_pi
    // / (G(0)^-1 + k_d)) depends on R.
    out.tendon_design_pose = Eigen::VectorXd::Zero(N);  // q = 0 unless a pose of the grid needs less
    for (std::size_t k = 0; k < in.R_range.size(); ++k) {
      const auto mq = tendon::TendonMap<N, double>::create(in.R_range[k]);
      if (!mq) {
        out.status = "map refused over the joint range";
        return out;
      }
      tendon::GainDesign<N, double> dq;
      if (tendon::design_gains(*mq, act, stiffness, targets, dq) != tendon::GainDesignStatus::ok) continue;
      if (dq.tendon.kp < out.tendon_kp) {
        const double scale = dq.tendon.kp / out.tendon_kp;
        out.tendon_kp = dq.tendon.kp;
        out.tension_pole *= scale;
        out.tendon_space_poles = dq.tendon_space_poles;
        out.tendon_design_pose = in.range_poses[k];
      }
    }
  }
  out.ki = d.stiffness.ki;
  out.integrator_limit = d.stiffness.integrator_limit;
  out.response_pole = d.stiffness.response_pole;
  out.integrator_poles = d.integrator_poles;
  // Each warning with the values it compared, as design_gains() compares them.
  const double fastest_joint = d.joint_space_poles.maxCoeff(), fastest_tendon = d.tendon_space_poles(N - 1);
  const double fastest_force = d.fastest_force_pole, fastest = d.fastest_pole;
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v);
    return std::string(b);
  };
  using W = tendon::GainWarning;
  auto raised = [&](W w) { return (d.warnings & static_cast<unsigned>(w)) != 0u; };
  if (raised(W::torque_loop_not_faster))
    out.warnings.push_back(std::string(tendon::to_string(W::torque_loop_not_faster)) + ": slowest torque-loop pole " +
                           num(d.torque_loop_poles(0)) + " rad/s against " + num(targets.loop_separation) + " x " +
                           num(fastest_joint) + " rad/s (the fastest joint-space pole); tension loop " +
                           num(d.tension_pole) + " rad/s against " + num(targets.loop_separation) + " x " +
                           num(fastest_tendon) + " rad/s (the fastest tendon-space pole)");
  if (raised(W::near_mechanical_pole))
    out.warnings.push_back(std::string(tendon::to_string(W::near_mechanical_pole)) + ": fastest force loop " +
                           num(fastest_force) + " rad/s > " + num(act.mechanical_pole) + " rad/s / " +
                           num(targets.mechanical_margin) + " = " +
                           num(act.mechanical_pole / targets.mechanical_margin) + " rad/s");
  if (raised(W::near_electrical_pole))
    out.warnings.push_back(std::string(tendon::to_string(W::near_electrical_pole)) + ": fastest force loop " +
                           num(fastest_force) + " rad/s > " + num(act.electrical_pole) + " rad/s / " +
                           num(targets.mechanical_margin) + " = " +
                           num(act.electrical_pole / targets.mechanical_margin) + " rad/s");
  if (raised(W::too_fast_for_sampling))
    out.warnings.push_back(std::string(tendon::to_string(W::too_fast_for_sampling)) + ": fastest pole " + num(fastest) +
                           " rad/s x dt " + num(1.0 / targets.sample_rate) +
                           " s = " + num(fastest / targets.sample_rate) + " > " + num(targets.max_pole_dt));
  return out;
}

}  // namespace tendon::experiments
