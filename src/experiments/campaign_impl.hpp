#pragma once
// The per-N part of the campaigns (campaign.hpp): the draws and one run on
// a finger of N joints. Included by the generated experiments_<N>.cpp.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

#include "tendon/experiments/campaign.hpp"
#include "tendon/experiments/experiments.hpp"
#include "tendon/experiments/faults.hpp"
#include "faults_impl.hpp"

namespace tendon::experiments {

namespace campaign_detail {

constexpr double kDeg = M_PI / 180.0;
constexpr double kDt = 1e-3;

// The transient fault scenarios a run may meet (faults.hpp).
inline const std::vector<std::string>& fault_pool() {
  static const std::vector<std::string> v = {"tension_bias",        "tension_dropout", "tension_stuck", "angle_dropout",
                                             "tension_dropout_two", "impact_light",    "impact"};
  return v;
}

// A portable uniform draw in [0, 1) from a 64-bit generator.
inline double uni(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * (1.0 / 9007199254740992.0); }
inline double uni(std::mt19937_64& g, double lo, double hi) { return lo + (hi - lo) * uni(g); }

struct Move {
  double at = 0, length = 0;  // [s]; length 0: a step
  Eigen::VectorXd to;         // [rad]
};

template <int N>
struct Draws {
  std::vector<Move> moves;
  tendon::sim::PlantConfig<N> plant;  // the nominal plant with its model errors
  std::int64_t stall_deadline = -1;   // the tick due here wakes stall_ns late
  std::int64_t stall_ns = 0;
  int fault = -1;  // index into fault_pool()
  double fault_at = 0, fault_end = 0;
};

// The reference at time t: each move from the previous target to its own.
inline Eigen::VectorXd reference_at(const std::vector<Move>& moves, const Eigen::VectorXd& start, double t) {
  Eigen::VectorXd q = start;
  for (const Move& m : moves) {
    if (t < m.at) break;
    const double a = m.length > 0 ? std::min(1.0, (t - m.at) / m.length) : 1.0;
    q = q + a * (m.to - q);
  }
  return q;
}

template <int N>
Draws<N> draw(const CampaignSettings& s, const SetupT<N>& nominal, std::uint64_t seed, CampaignRow& row) {
  std::mt19937_64 g(seed);
  Draws<N> d;
  const FingerSpec& f = s.finger;
  // The reference: one to three moves, steps or ramps, the last done by
  // duration - settle (a final hold long enough to judge recovery).
  const double last_end = std::max(0.2, s.duration - s.settle);
  const int count = 1 + static_cast<int>(g() % 3);
  double t = uni(g, 0.0, std::min(0.3, last_end / 2));
  for (int m = 0; m < count; ++m) {
    Move mv;
    mv.at = t;
    mv.length = uni(g) < 0.5 ? 0.0 : uni(g, 0.2, 1.0);
    if (mv.at + mv.length > last_end) {
      if (m > 0) break;
      mv.length = std::max(0.0, last_end - mv.at);
    }
    mv.to.resize(N);
    for (int j = 0; j < N; ++j) {
      const double step = std::abs(j < f.step_deg.size() ? f.step_deg(j) : 20.0) * kDeg;
      const double lo = std::max(nominal.plant.q_min(j) + 5.0 * kDeg, -10.0 * kDeg);
      const double hi = std::min(nominal.plant.q_max(j) - 5.0 * kDeg, std::max(step, 20.0 * kDeg));
      mv.to(j) = uni(g, lo, std::max(lo, hi));
    }
    d.moves.push_back(mv);
    t = mv.at + mv.length + uni(g, 0.4, 1.0);
  }
  row.moves = static_cast<int>(d.moves.size());
  Eigen::VectorXd prev = Eigen::VectorXd::Zero(N);
  for (const Move& m : d.moves) {
    row.largest_move_deg = std::max(row.largest_move_deg, (m.to - prev).cwiseAbs().maxCoeff() / kDeg);
    prev = m.to;
  }
  // Model errors within the file's tolerances; the controller keeps the nominal model.
  const ToleranceSpec& tol = f.tolerances;
  d.plant = nominal.plant;
  for (int k = 0; k < N + 1; ++k) {
    const double ks = uni(g, 1.0 - tol.tendon_stiffness, 1.0 + tol.tendon_stiffness);
    d.plant.tendon_stiffness(k) *= ks;
    row.stiffness_error = std::max(row.stiffness_error, std::abs(ks - 1.0));
    // G(0) ~ rho / K_e: scaling both motor constants by 1/g scales G(0) by
    // about g (exactly as dc_gain() computes).
    auto& m = d.plant.motors[static_cast<std::size_t>(k)];
    const double g0 = tendon::sim::dc_gain(m);
    const double gs = uni(g, 1.0 - tol.dc_gain, 1.0 + tol.dc_gain);
    m.torque_constant /= gs;
    m.back_emf_constant /= gs;
    row.dc_gain_error = std::max(row.dc_gain_error, std::abs(tendon::sim::dc_gain(m) / g0 - 1.0));
    for (int j = 0; j < N; ++j) {
      const double rs = uni(g, 1.0 - tol.moment_arm, 1.0 + tol.moment_arm);
      d.plant.R(j, k) *= rs;  // the whole polynomial where the arm changes with the pose
      for (auto& term : d.plant.arm_terms) term(j, k) *= rs;
      if (nominal.plant.R(j, k) != 0.0) row.radius_error = std::max(row.radius_error, std::abs(rs - 1.0));
    }
    const double lg = uni(g, 1.0 - tol.load_cell_gain, 1.0 + tol.load_cell_gain);
    const double lo = uni(g, -tol.load_cell_offset, tol.load_cell_offset);
    d.plant.sensors.tension.gain(k) = lg;
    d.plant.sensors.tension.bias(k) += lo;
    row.load_cell_gain_error = std::max(row.load_cell_gain_error, std::abs(lg - 1.0));
    row.load_cell_offset = std::max(row.load_cell_offset, std::abs(lo));
  }
  // Sheath friction in one run of ten, mu theta per tendon from a sixth of
  // the file's tolerance to all of it (R2: 0.05 to 0.3; the plant then runs
  // on Runge-Kutta sub-steps, 6 times the CPU). None where the file states none.
  if (uni(g) < 0.1) {
    const double scale = tol.sheath_friction / 0.3;
    for (int k = 0; k < N + 1; ++k) {
      d.plant.sheath_friction(k) = uni(g, 0.05, 0.3) * scale;
      row.sheath_friction = std::max(row.sheath_friction, d.plant.sheath_friction(k));
    }
  }
  d.plant.seed = seed;  // the run's own sensor noise
  // Timing: jitter on every tick (run_one), and a stall in three runs of ten.
  if (uni(g) < 0.3) {
    const double ms = std::exp(uni(g, std::log(5.0), std::log(200.0)));
    const double at = uni(g, 0.1, std::max(0.2, s.duration - s.settle + 0.5));
    d.stall_deadline = static_cast<std::int64_t>(at / kDt);
    d.stall_ns = static_cast<std::int64_t>(ms * 1e6);
    row.stall_ms = static_cast<double>(d.stall_ns) * 1e-6;
    row.stall_at = static_cast<double>(d.stall_deadline) * kDt;
  }
  // A fault in four runs of ten.
  if (uni(g) < 0.4) {
    d.fault = static_cast<int>(g() % fault_pool().size());
    d.fault_at = std::floor(uni(g, 0.2, std::max(0.3, s.duration - s.settle + 0.5)) / kDt) * kDt;
    const bool impact = fault_pool()[static_cast<std::size_t>(d.fault)].rfind("impact", 0) == 0;
    d.fault_end = d.fault_at + (impact ? faults_detail::kImpactDuration : std::floor(uni(g, 0.05, 0.5) / kDt) * kDt);
    row.fault = fault_pool()[static_cast<std::size_t>(d.fault)];
    row.fault_at = d.fault_at;
  }
  return d;
}

// The controller's configuration with its sheath correction: each tendon's
// drawn mu theta times a factor within 1 +- sheath_error, from a stream of
// its own (CampaignPlan::sheath_compensation).
template <class Config, class PlantConfig>
Config sheath_corrected(const CampaignSettings& s, Config c, const PlantConfig& plant, std::uint64_t seed) {
  if (!s.sheath_compensation) return c;
  std::mt19937_64 g(seed ^ 0x9e3779b97f4a7c15ULL);
  for (Eigen::Index i = 0; i < c.sheath.friction.size(); ++i)
    c.sheath.friction(i) = plant.sheath_friction(i) * uni(g, 1.0 - s.sheath_error, 1.0 + s.sheath_error);
  return c;
}

// The controller (on the arms at the measured pose where they change with
// it), with one motor driven at full voltage over [from, to): the oracle
// that classifies slack.
template <class Inner, class Arms>
struct Pulling {
  using Input = typename Inner::Input;
  using Output = typename Inner::Output;
  using Reference = typename Inner::Reference;
  using Scalar = typename Inner::Scalar;
  Inner inner;
  int tendon = -1;
  double from = 0, to = 0, u_max = 0;
  const double* now = nullptr;
  const Arms* arms = nullptr;
  tendon::ControlStatus update(const Input& in, const Reference& ref, Output& out) {
    const tendon::ControlStatus st = experiments_detail::update_at_pose(inner, *arms, in, ref, out);
    if (tendon >= 0 && *now >= from && *now < to) out.u(tendon) = static_cast<Scalar>(u_max);
    return st;
  }
};

struct Oracle {
  int tendon = -1;
  double from = 0, to = 0;
};

struct Outcome {
  double slack_at = -1;
  int slack_tendon = -1;
  double oracle_min = 0;  // with an oracle: the least tension of its tendon over its window [N]
};

template <int N>
Outcome simulate(const CampaignSettings& s, const SetupT<N>& nominal, const FaultSettings& fs, const Draws<N>& d,
                 std::uint64_t seed, const Oracle& oracle, CampaignRow* row, std::vector<CampaignSample>* trace) {
  using Inner = tendon::JointSpaceController<N, double>;
  using Controller = Pulling<Inner, decltype(nominal.arms)>;
  tendon::sim::Plant<N> plant(d.plant);
  double now = 0;
  double u_max = 1e300;
  for (const auto& m : nominal.plant.motors) u_max = std::min(u_max, m.rated_voltage);
  Controller ctl{*Inner::create(nominal.tda, sheath_corrected(s, nominal.joint_config, d.plant, seed)),
                 oracle.tendon,
                 oracle.from,
                 oracle.to,
                 u_max,
                 &now,
                 &nominal.arms};
  preload(plant, nominal, ctl.inner);
  const LatencyHistogram* hist = s.latency.total() > 0 ? &s.latency : &builtin_latency();
  const std::uint64_t timing_seed = seed ^ 0x5bd1e995u;
  // The stall falls on the first tick due at or after its deadline (jitter
  // may make a tick skip the deadline itself).
  bool stalled = false;
  tendon::sim::LateTicks<tendon::sim::Plant<N>, Controller> clock(
      1.0 / kDt, [&](std::int64_t deadline) -> std::int64_t {
        const std::int64_t l = hist->draw(uniform_of(timing_seed, static_cast<std::uint64_t>(deadline)));
        if (!stalled && d.stall_deadline >= 0 && deadline >= d.stall_deadline) {
          stalled = true;
          return l + d.stall_ns;
        }
        return l;
      });
  clock.set_watchdog(static_cast<std::int64_t>(std::llround(s.watchdog * 1e9)),
                     faults_detail::drive_hold(nominal, ctl.inner, s.hold_tension));

  // The fault, from the scenarios of faults.hpp.
  std::function<void(tendon::sim::Plant<N>&)> set, clear;
  if (d.fault >= 0) {
    const auto plan = faults_detail::plan_of<N>(fs, nominal);
    for (const auto& sc : faults_detail::scenarios<N>(plan, fs, nominal))
      if (sc.name == fault_pool()[static_cast<std::size_t>(d.fault)]) {
        set = sc.set;
        clear = sc.clear;
      }
  }
  const auto k_on = static_cast<std::int64_t>(d.fault_at / kDt + 0.5);
  const auto k_off = static_cast<std::int64_t>(d.fault_end / kDt + 0.5);
  const auto ticks = static_cast<std::int64_t>(s.duration / kDt + 0.5);
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(N);
  double largest = 0;
  for (const Move& m : d.moves) largest = std::max(largest, m.to.cwiseAbs().maxCoeff());
  const double band = std::max(1.0 * kDeg, 0.02 * largest);
  const double tol = 1e-9 * fs.f_max;

  typename Controller::Input in;
  typename Controller::Output out;
  typename Controller::Reference ref;
  ref.mode = tendon::ControlMode::stiffness;
  tendon::ControlStatus status = tendon::ControlStatus::ok;
  Outcome oc;
  oc.oracle_min = 1e300;
  double lowest = 1e300, highest = -1e300, sum_e2 = 0, sum_d2 = 0, worst_late = 0;
  // The designed response (35): each joint first order at its pole of the
  // joint law, p_j = k_pj K_j / (G(0)^-1 + k_d), exact for the held sample.
  const Eigen::VectorXd poles =
      nominal.choice.kp_joint.cwiseProduct(nominal.model.K) / (1.0 / nominal.model.dc_gain + nominal.model.kd);
  const Eigen::VectorXd follow = (1.0 - (-poles * kDt).array().exp()).matrix();
  Eigen::VectorXd designed = start;
  std::int64_t slack = 0, outside = 0, nonfinite = 0;
  for (std::int64_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * kDt;
    now = t;
    if (set && k == k_on) set(plant);
    if (clear && k == k_off) clear(plant);
    const Eigen::VectorXd q_ref = reference_at(d.moves, start, t);
    ref.q_d = q_ref;
    const int ran = clock.advance(plant, ctl, in, ref, out, (k + 1) * clock.period_ns(), status);
    const auto& st = plant.state();
    if (ran > 0) {
      if (!out.u.allFinite()) ++nonfinite;
      if (!(out.f_d.minCoeff() >= fs.f_min - tol) || !(out.f_d.maxCoeff() <= fs.f_max + tol)) ++outside;
    }
    // The tendons' own tensions (with sheath friction the load cells read
    // the actuator's side).
    Eigen::Index i = 0;
    const double fmin = st.finger_tension.minCoeff(&i);
    lowest = std::min(lowest, fmin);
    highest = std::max(highest, st.finger_tension.maxCoeff());
    if (fmin < fs.f_min / 2) {
      if (oc.slack_at < 0) {
        oc.slack_at = t + kDt;
        oc.slack_tendon = static_cast<int>(i);
      }
      ++slack;
    }
    // The oracle's tendon, from the first sample its pull can have reached.
    if (oracle.tendon >= 0 && t + kDt > oracle.from + kDt && t + kDt <= oracle.to)
      oc.oracle_min = std::min(oc.oracle_min, st.finger_tension(oracle.tendon));
    const double e = (st.q - q_ref).cwiseAbs().maxCoeff();
    sum_e2 += e * e;
    designed += follow.cwiseProduct(q_ref - designed);
    const double dev = (st.q - designed).cwiseAbs().maxCoeff();
    sum_d2 += dev * dev;
    if (t + kDt > s.duration - 0.5) worst_late = std::max(worst_late, e);
    if (trace != nullptr) trace->push_back({t + kDt, st.q, q_ref, st.finger_tension});
  }
  if (row != nullptr) {
    row->nonfinite_commands = nonfinite;
    row->requests_outside = outside;
    row->lowest_tension = lowest;
    row->highest_tension = highest;
    row->slack_ms = static_cast<double>(slack) * kDt * 1e3;
    row->slack_at = oc.slack_at;
    row->slack_tendon = oc.slack_tendon;
    row->tracking_rms_deg = std::sqrt(sum_e2 / static_cast<double>(std::max<std::int64_t>(ticks, 1))) / kDeg;
    const auto& st = plant.state();
    row->final_error_deg = (st.q - reference_at(d.moves, start, s.duration)).cwiseAbs().maxCoeff() / kDeg;
    row->deviation_rms_deg = std::sqrt(sum_d2 / static_cast<double>(std::max<std::int64_t>(ticks, 1))) / kDeg;
    row->final_deviation_deg = (st.q - designed).cwiseAbs().maxCoeff() / kDeg;
    row->recovered = worst_late <= band;
    row->watchdog_trips = clock.watchdog_trips();
    row->max_interval_ms = static_cast<double>(clock.max_interval_ns()) * 1e-6;
  }
  return oc;
}

inline FaultSettings fault_settings_of(const CampaignSettings& s) {
  FaultSettings fs = fault_settings(s.finger);
  fs.baseline = false;
  fs.integrator = s.integrator;
  fs.tolerance_margin = true;
  return fs;
}

// One run: the draws, the run, and for a run that slackened the oracle:
// the same run with the slackening tendon's motor at full voltage from the
// last event before the slack (a fault set, a stall, a move of the
// reference; at most 50 ms before it) to 100 ms after. Slack that even this
// cannot prevent is unavoidable; otherwise it is the controller's shortfall.
template <int N>
CampaignRow one(const CampaignSettings& s, const SetupT<N>& nominal, const FaultSettings& fs, std::int64_t run,
                std::uint64_t seed, std::vector<CampaignSample>* trace) {
  const auto t0 = std::chrono::steady_clock::now();
  CampaignRow row;
  row.run = run;
  row.seed = seed;
  const Draws<N> d = draw<N>(s, nominal, seed, row);
  const Outcome oc = simulate<N>(s, nominal, fs, d, seed, Oracle{}, &row, trace);
  if (oc.slack_at >= 0) {
    double event = 0;
    for (const Move& m : d.moves)
      if (m.at <= oc.slack_at) event = std::max(event, m.at);
    if (d.fault >= 0 && d.fault_at <= oc.slack_at) event = std::max(event, d.fault_at);
    if (d.stall_deadline >= 0 && static_cast<double>(d.stall_deadline) * kDt <= oc.slack_at)
      event = std::max(event, static_cast<double>(d.stall_deadline) * kDt);
    Oracle o;
    o.tendon = oc.slack_tendon;
    // At least 2 ms before the slack, so that the pull has a tick to act.
    o.from = std::min(std::max(event, oc.slack_at - 0.05), oc.slack_at - 2.0 * kDt);
    o.to = oc.slack_at + 0.1;
    const Outcome again = simulate<N>(s, nominal, fs, d, seed, o, nullptr, nullptr);
    row.slack_class = again.oracle_min < fs.f_min / 2 ? "unavoidable" : "shortfall";
  }
  row.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return row;
}

}  // namespace campaign_detail

template <int N>
CampaignRow run_campaign_seed_n(const CampaignSettings& s, std::int64_t run, std::uint64_t seed,
                                std::vector<CampaignSample>* trace) {
  const FaultSettings fs = campaign_detail::fault_settings_of(s);
  const SetupT<N> nominal = faults_detail::setup_of<N>(fs);
  return campaign_detail::one<N>(s, nominal, fs, run, seed, trace);
}

template <int N>
std::vector<CampaignRow> run_campaign_n(const CampaignSettings& s,
                                        const std::function<void(std::int64_t, std::int64_t)>& progress) {
  const FaultSettings fs = campaign_detail::fault_settings_of(s);
  const SetupT<N> nominal = faults_detail::setup_of<N>(fs);
  std::vector<std::int64_t> mine;
  for (std::int64_t i = s.shard - 1; i < s.runs; i += s.shards) mine.push_back(i);
  std::vector<CampaignRow> rows(mine.size());
  std::atomic<std::size_t> next{0}, done{0};
  unsigned jobs = s.jobs > 0 ? static_cast<unsigned>(s.jobs) : std::max(1u, std::thread::hardware_concurrency());
  jobs = static_cast<unsigned>(std::min<std::size_t>(jobs, std::max<std::size_t>(mine.size(), 1)));
  std::exception_ptr failure;
  std::mutex failure_lock;
  std::atomic<bool> failed{false};
  auto work = [&] {
    try {
      for (std::size_t k = next++; k < mine.size(); k = next++) {
        rows[k] = campaign_detail::one<N>(s, nominal, fs, mine[k], campaign_run_seed(s.seed, mine[k]), nullptr);
        ++done;
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_lock);
      if (!failure) failure = std::current_exception();
      next = mine.size();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (unsigned j = 0; j < jobs; ++j) pool.emplace_back(work);
  const auto total = static_cast<std::int64_t>(mine.size());
  while (done.load() < mine.size() && !failed.load()) {
    if (progress) progress(static_cast<std::int64_t>(done.load()), total);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  if (progress) progress(total, total);
  return rows;
}

}  // namespace tendon::experiments
