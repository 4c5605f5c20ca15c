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
#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>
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

/// What a drive does while its watchdog holds (LateTicks::set_watchdog).
/// With `tension` 0 it holds its actuator where it is, whatever the
/// tension (Plant::set_hold, as a brake would). With a `tension` > 0 it
/// holds position only while its tendon reads at least that much; where
/// the finger coasts away from the held actuator and the tendon reads less,
/// the drive lets go and runs a tension loop of its own to `tension`,
///   u = r tension + gain (tension - f) - damping xdot,
/// reeling the tendon in, and holds position again once it reads `tension`
/// or more and is no longer reeling in. An actuator reeling in when the
/// watchdog trips goes on with that loop (a brake would stop it at once,
/// and the tendon would go slack as the finger moves on). The drive reads
/// the tendon's load cell and its encoder every `period`; a reading that is
/// not finite holds position.
struct DriveHold {
  double tension = 0.0;        ///< the tension the drive keeps the tendon at, at least [N]; 0: hold position only
  double stall_voltage = 0.0;  ///< r, the voltage that holds one newton at stall [V/N]
  double gain = 0.0;           ///< its tension loop's gain [V/N]
  double damping = 0.0;        ///< on the actuator's velocity [V·s/m]
  double period = 2.5e-4;      ///< the drive's loop [s]
};

/// Ticks in simulated time that wake late, as a loop on a desktop kernel
/// does. Each period has a deadline d * period; the tick due there wakes
/// lateness(d) after it (0: on time). Between ticks the plant runs on with
/// the last command; a tick tells the controller the measured time since
/// the one before (ControllerInput::interval). A tick that wakes past later
/// deadlines skips them, as run_wall_clock() does: the next tick is due at
/// the first deadline after it woke. The first tick (deadline 0) is on
/// time. Time counts in whole nanoseconds, so where the period is a whole
/// number of nanoseconds (1 kHz: 1,000,000) on-time ticks step the plant by
/// exactly one period and a run with no lateness repeats run_simulated()
/// bit for bit.
///
/// The drive's watchdog (set_watchdog): a drive that has had no new
/// command for `timeout` holds every actuator (DriveHold: where it is, or
/// where it is while its tendon stays taut) until the next command comes,
/// which restores the holds the plant had before (unless someone changed
/// them meanwhile). Off (0) unless set.
template <class Plant, class Controller>
class LateTicks {
 public:
  using Input = typename Controller::Input;
  using Output = typename Controller::Output;
  using Reference = typename Controller::Reference;
  using Command = Eigen::Matrix<double, Plant::kTendons, 1>;
  /// lateness(d) [ns] of the tick due at deadline d (negative counts as 0).
  using Lateness = std::function<std::int64_t(std::int64_t)>;

  LateTicks(double rate_hz, Lateness lateness)
      : period_(static_cast<std::int64_t>(std::llround(1e9 / rate_hz))), lateness_(std::move(lateness)) {}

  /// Runs every tick due before `until` [ns since the start] with reference
  /// `ref` and steps the plant to `until`. Returns the number of ticks run;
  /// `status` is the last tick's. Allocation-free if the plant step, the
  /// controller and lateness() are.
  int advance(Plant& plant, Controller& controller, Input& in, const Reference& ref, Output& out, std::int64_t until,
              ControlStatus& status) {
    int ran = 0;
    while (next_ < until) {
      if (next_ > now_) run_plant(plant, next_);
      if (holding_) {  // a command again: the drive lets go
        // The holds as the drive left them, else someone changed them meanwhile: theirs stand.
        if (plant.hold() == drive_hold_) plant.set_hold(saved_hold_);
        holding_ = false;
      }
      read_sensors(plant.sensors(), in);
      using Scalar = typename Controller::Scalar;
      in.interval = ticks_ == 0 ? Scalar(0) : static_cast<Scalar>(static_cast<double>(now_ - last_) / 1e9);
      status = controller.update(in, ref, out);
      command_ = out.u.template cast<double>();
      const std::int64_t late = now_ - deadline_ * period_;
      if (late > max_lateness_) max_lateness_ = late;
      if (ticks_ > 0 && now_ - last_ > max_interval_) max_interval_ = now_ - last_;
      last_ = now_;
      ++ticks_;
      ++ran;
      const std::int64_t d = now_ / period_ + 1;  // the first deadline after now
      skipped_ += d - deadline_ - 1;
      deadline_ = d;
      const std::int64_t l = lateness_ ? lateness_(d) : 0;
      next_ = d * period_ + (l > 0 ? l : 0);
    }
    if (until > now_) run_plant(plant, until);
    return ran;
  }

  /// The drive's watchdog timeout [ns]; 0 turns it off. `hold`: what the
  /// drive does while it holds (by default, hold position).
  void set_watchdog(std::int64_t timeout_ns, const DriveHold& hold = {}) noexcept {
    watchdog_ = timeout_ns > 0 ? timeout_ns : 0;
    hold_ = hold;
    hold_period_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(hold.period * 1e9)));
  }

  std::int64_t period_ns() const noexcept { return period_; }
  std::int64_t watchdog_trips() const noexcept { return trips_; }  ///< times the watchdog held the actuators
  bool watchdog_holding() const noexcept { return holding_; }
  std::int64_t now_ns() const noexcept { return now_; }
  std::int64_t ticks() const noexcept { return ticks_; }                   ///< ticks run
  std::int64_t skipped() const noexcept { return skipped_; }               ///< deadlines passed without a tick
  std::int64_t max_lateness_ns() const noexcept { return max_lateness_; }  ///< after the deadline
  std::int64_t max_interval_ns() const noexcept { return max_interval_; }  ///< between two ticks

 private:
  void run_plant(Plant& plant, std::int64_t to) {
    if (watchdog_ > 0 && ticks_ > 0 && !holding_ && to > last_ + watchdog_) {
      const std::int64_t trip = last_ + watchdog_;
      if (trip > now_) {
        plant.step(command_, static_cast<double>(trip - now_) / 1e9);
        now_ = trip;
      }
      saved_hold_ = plant.hold();
      // A drive that holds tension decides from its readings, the first
      // period included: an actuator reeling in at the trip goes on reeling in.
      if (!(hold_.tension > 0.0)) plant.set_hold(true);
      drive_hold_ = plant.hold();
      reeling_.fill(true);
      holding_ = true;
      ++trips_;
    }
    if (holding_ && hold_.tension > 0.0) {
      hold_tension(plant, to);
      return;
    }
    if (to > now_) plant.step(command_, static_cast<double>(to - now_) / 1e9);
    now_ = to;
  }

  // The drives' hold with a tension (DriveHold), one drive period at a time.
  void hold_tension(Plant& plant, std::int64_t to) {
    while (now_ < to) {
      const std::int64_t next = std::min(to, now_ + hold_period_);
      const auto& s = plant.sensors();
      Command u = command_;  // a held actuator's winding keeps the last command, as under the plain hold
      typename Plant::HoldMask mask{};
      for (int k = 0; k < Plant::kTendons; ++k) {
        const auto i = static_cast<std::size_t>(k);
        const double f = s.tension(k), v = s.actuator_velocity(k);
        reeling_[i] = std::isfinite(f) && std::isfinite(v) && (f < hold_.tension || (reeling_[i] && v > 0.0));
        mask[i] = !reeling_[i];
        if (reeling_[i])
          u(k) = hold_.stall_voltage * hold_.tension + hold_.gain * (hold_.tension - f) - hold_.damping * v;
      }
      if (mask != plant.hold()) plant.set_hold(mask);
      drive_hold_ = mask;
      plant.step(u, static_cast<double>(next - now_) / 1e9);
      now_ = next;
    }
  }

  std::int64_t period_;
  Lateness lateness_;
  Command command_ = Command::Zero();
  std::int64_t now_ = 0, next_ = 0, last_ = 0, deadline_ = 0;
  std::int64_t ticks_ = 0, skipped_ = 0, max_lateness_ = 0, max_interval_ = 0;
  std::int64_t watchdog_ = 0, trips_ = 0;
  DriveHold hold_;
  std::int64_t hold_period_ = 250000;  // [ns]
  bool holding_ = false;
  typename Plant::HoldMask saved_hold_{};
  typename Plant::HoldMask drive_hold_{};  // the holds the drive set last
  typename Plant::HoldMask reeling_{};     // the drives running their tension loop
};

/// Period lateness statistics of a wall-clock run.
struct LatenessStats {
  std::int64_t ticks = 0;     ///< ticks run
  std::int64_t overruns = 0;  ///< ticks that ended past the next deadline
  std::int64_t skipped = 0;   ///< periods dropped to catch up
  double p50 = 0.0;           ///< median wake-up lateness [s]
  double p99 = 0.0;           ///< 99th percentile lateness [s]
  double p999 = 0.0;          ///< 99.9th percentile lateness [s]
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
/// an overrun; the periods it missed are skipped, not run in a burst. The
/// plant runs on with each command for the time until the next tick really
/// woke (one period when on time, longer when late), and the controller is
/// told that interval (ControllerInput::interval). The plant is stepped
/// when the next tick wakes: reference(k, t) gets tick k's wake time t on
/// the plant's clock, and log(k, t - period, ...) sees the plant as tick k
/// found it, at t (so that t + period, as in run_simulated(), is the time
/// of the state it sees). After the last tick the plant runs one more
/// period on its command.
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
