#pragma once
// Implementation of run_wall_clock (included by tendon/sim/loop.hpp).

#include <sched.h>
#include <sys/mman.h>

namespace tendon::sim {

template <class Plant, class Controller, class ReferenceFn, class LogFn>
LatenessStats run_wall_clock(Plant& plant, Controller& controller, const LoopConfig& cfg, ReferenceFn&& reference,
                             LogFn&& log, bool try_realtime) {
  LatenessStats stats;
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  if (try_realtime) {
    sched_param sp{};
    sp.sched_priority = 80;
    stats.fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
    stats.locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  }
  const double dt = 1.0 / cfg.rate_hz;
  const auto period = static_cast<std::int64_t>(1e9 / cfg.rate_hz + 0.5);
  const auto ticks = static_cast<std::int64_t>(cfg.duration * cfg.rate_hz + 0.5);
  std::vector<double> lateness;
  std::vector<double> durations;
  lateness.reserve(static_cast<std::size_t>(ticks));
  durations.reserve(static_cast<std::size_t>(ticks));
  typename Controller::Input in;
  typename Controller::Output out;
  using Scalar = typename Controller::Scalar;
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  std::int64_t next = detail::to_ns(now) + period;
  std::int64_t start = 0, previous = 0;  // when the first and the last tick woke
  Eigen::Matrix<double, Plant::kTendons, 1> held = Eigen::Matrix<double, Plant::kTendons, 1>::Zero();
  for (std::int64_t k = 0; k < ticks; ++k) {
    const timespec deadline = detail::from_ns(next);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) != 0) {
    }
    clock_gettime(CLOCK_MONOTONIC, &now);
    const std::int64_t woke = detail::to_ns(now);
    const std::int64_t late = woke - next;
    lateness.push_back(static_cast<double>(late) * 1e-9);
    if (k == 0) start = previous = woke;
    // The plant ran on with the last command for as long as the loop really
    // took (one period when on time, longer when late); the controller is
    // told that interval.
    const double interval = static_cast<double>(woke - previous) * 1e-9;
    if (k > 0) plant.step(held, interval);
    previous = woke;
    const double t = static_cast<double>(woke - start) * 1e-9;  // the plant's time
    const typename Controller::Reference ref = reference(k, t);
    read_sensors(plant.sensors(), in);
    in.interval = static_cast<Scalar>(k == 0 ? 0.0 : interval);
    const ControlStatus status = controller.update(in, ref, out);
    held = out.u.template cast<double>();
    clock_gettime(CLOCK_MONOTONIC, &now);
    durations.push_back(static_cast<double>(detail::to_ns(now) - woke) * 1e-9);
    log(k, t - dt, plant, in, out, status);  // the plant as the tick found it, at t
    next += period;
    const std::int64_t end = detail::to_ns(now);
    if (end > next) {
      // This tick ran past the next deadline: skip the periods it missed
      // rather than running them back to back.
      ++stats.overruns;
      const std::int64_t missed = (end - next) / period + 1;
      stats.skipped += missed;
      next += missed * period;
    }
  }
  if (ticks > 0) plant.step(held, dt);  // the last command, for one period
  stats.ticks = ticks;
  std::vector<double> sorted = lateness;
  stats.p50 = detail::quantile(sorted, 0.5);
  stats.p99 = detail::quantile(sorted, 0.99);
  stats.p999 = detail::quantile(sorted, 0.999);
  stats.max = lateness.empty() ? 0.0 : *std::max_element(lateness.begin(), lateness.end());
  stats.tick_p50 = detail::quantile(durations, 0.5);
  stats.tick_max = durations.empty() ? 0.0 : *std::max_element(durations.begin(), durations.end());
  return stats;
}

}  // namespace tendon::sim
