#pragma once
/// \file
/// The fixed-rate loop that runs a controller against a plant (host only).
/// The runner owns timing; each tick is read (sensors), update (the
/// controller, a pure function of its input and state), write (commands to
/// the plant, which advances one period). Two clocks: simulated time
/// (deterministic, as fast as the machine allows) and the wall clock
/// (absolute deadlines with clock_nanosleep; late ticks are counted and
/// missed periods skipped).

#include <time.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tendon/controller.hpp"

namespace tendon::sim {

/// Rate and length of a run.
struct LoopConfig {
  double rate_hz = 1000.0;  ///< controller rate [Hz]
  double duration = 1.0;    ///< simulated or wall time to run [s]
};

/// Copies plant readings into the controller's input (read step).
template <class Sensors, int N, class Scalar>
void read_sensors(const Sensors& s, ControllerInput<N, Scalar>& in) noexcept {
  in.tension = s.tension.template cast<Scalar>();
  in.actuator_velocity = s.actuator_velocity.template cast<Scalar>();
  in.joint_angle = s.joint_angle.template cast<Scalar>();
}

/// One tick: read, update, write. Allocation-free if the plant step is.
/// \return the controller's status of the tick
template <class Plant, class Controller>
ControlStatus tick(Plant& plant, Controller& controller, typename Controller::Input& in,
                   const typename Controller::Reference& ref, typename Controller::Output& out, double dt) noexcept {
  read_sensors(plant.sensors(), in);
  const ControlStatus st = controller.update(in, ref, out);
  plant.step(out.u.template cast<double>(), dt);
  return st;
}

/// Runs ticks in simulated time. reference(k, t) gives the reference of
/// tick k at time t [s]; log(k, t, plant, in, out, status) sees each tick
/// after the plant stepped, with the ControlStatus update() returned (it
/// may allocate; the tick does not).
/// \return number of ticks run
template <class Plant, class Controller, class ReferenceFn, class LogFn>
std::int64_t run_simulated(Plant& plant, Controller& controller, const LoopConfig& cfg, ReferenceFn&& reference,
                           LogFn&& log) {
  const double dt = 1.0 / cfg.rate_hz;
  const auto ticks = static_cast<std::int64_t>(cfg.duration * cfg.rate_hz + 0.5);
  typename Controller::Input in;
  typename Controller::Output out;
  for (std::int64_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * dt;
    const typename Controller::Reference ref = reference(k, t);
    const ControlStatus status = tick(plant, controller, in, ref, out, dt);
    log(k, t, plant, in, out, status);
  }
  return ticks;
}

/// Period lateness statistics of a wall-clock run.
struct LatenessStats {
  std::int64_t ticks = 0;     ///< ticks run
  std::int64_t overruns = 0;  ///< ticks that ended past the next deadline
  std::int64_t skipped = 0;   ///< periods dropped to catch up
  double p50 = 0.0;           ///< median wake-up lateness [s]
  double p99 = 0.0;           ///< 99th percentile lateness [s]
  double max = 0.0;           ///< largest lateness [s]
  double tick_p50 = 0.0;      ///< median duration of the tick itself [s]
  double tick_max = 0.0;      ///< longest tick [s]
  bool fifo = false;          ///< SCHED_FIFO was granted
  bool locked = false;        ///< mlockall succeeded
};

namespace detail {
inline std::int64_t to_ns(const timespec& ts) noexcept {
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}
inline timespec from_ns(std::int64_t ns) noexcept {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(ns % 1000000000LL);
  return ts;
}
inline double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}
}  // namespace detail

/// Runs ticks on the wall clock at cfg.rate_hz, sleeping to absolute
/// deadlines (next += period). A tick that ends past the next deadline is
/// an overrun; the periods it missed are skipped, not run in a burst.
/// log(k, t, plant, in, out, status) is called as by run_simulated, outside
/// the timed part of the tick. Tries SCHED_FIFO and mlockall when
/// try_realtime is set and carries on without them if refused. Timer slack
/// is set to 1 ns (measured here: p99 lateness 19 us instead of 75 us with
/// the default 50 us slack).
template <class Plant, class Controller, class ReferenceFn, class LogFn>
LatenessStats run_wall_clock(Plant& plant, Controller& controller, const LoopConfig& cfg, ReferenceFn&& reference,
                             LogFn&& log, bool try_realtime = false);

}  // namespace tendon::sim

#include "tendon/sim/detail/loop_wall_clock.hpp"
