#pragma once
/// \file
/// The messages of the processor-in-the-loop link between `tendon-sim pil`
/// (the host: plant, sensors, drives) and the fw_pil image (the target: the
/// controller), carried in link.hpp's frames (docs/firmware.md, "Processor
/// in the loop"). Host and target code; no heap, no exceptions.
///
/// One tick: the host sends a `data` frame (the readings and the
/// reference, stamped with the tick's sequence number), then a `sync`
/// frame, which stands for the board's 1 kHz timer interrupt in simulated
/// time; the target answers every sync with one `reply` (the commands and
/// how the tick ran). Faults are injected on data frames only.

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <optional>

#include "tendon/controller.hpp"
#include "tendon/joint_space_controller.hpp"
#include "tendon/link.hpp"
#include "tendon/tendon_space_controller.hpp"

namespace tendon::pil {

/// Joints a PIL image runs at most (tendons: one more).
inline constexpr int kMaxJoints = 4;
/// Consecutive lost ticks after which the target holds (the controller's
/// fault hold: the last command decays to 0 V, docs/faults.md); before
/// that it repeats its last command.
inline constexpr int kLostTicksBeforeHold = 3;

enum class Type : std::uint8_t {
  config = 'C',  ///< host: the finger's map, limits and the law's configuration
  ready = 'A',   ///< target: the configuration was taken (or why not)
  data = 'D',    ///< host: one tick's readings and reference
  sync = 'S',    ///< host: the tick is due (the timer interrupt)
  reply = 'R',   ///< target: the tick's commands and status
  quit = 'Q',    ///< host: the run is over
  end = 'E',     ///< target: what it counted over the run
};

/// How the target ran a tick.
enum class LinkState : std::uint8_t {
  fresh,  ///< a good data frame of this tick: the controller ran
  coast,  ///< lost, fewer than kLostTicksBeforeHold in a row: the last command again
  held,   ///< lost, kLostTicksBeforeHold or more in a row: the controller's fault hold
};

/// Why a tick was lost: of what arrived since the previous sync, in this
/// order: a late frame, a frame numbered ahead, a corrupt frame, nothing.
enum class Lost : std::uint8_t {
  none,             ///< not lost
  missing,          ///< no data frame arrived
  corrupt,          ///< only frames that failed their CRC (or framing)
  late,             ///< only data frames of earlier ticks (delayed)
  out_of_sequence,  ///< a data frame numbered after this tick
};

/// Why the target refused a configuration (Ready::status).
enum class ConfigStatus : std::uint8_t {
  ok,
  bad_message,
  joints_not_supported,
  map_refused,
  tda_refused,
  controller_refused
};

constexpr const char* to_string(ConfigStatus s) noexcept {
  switch (s) {
    case ConfigStatus::ok: return "ok";
    case ConfigStatus::bad_message: return "bad_message";
    case ConfigStatus::joints_not_supported: return "joints_not_supported";
    case ConfigStatus::map_refused: return "map_refused";
    case ConfigStatus::tda_refused: return "tda_refused";
    case ConfigStatus::controller_refused: return "controller_refused";
  }
  return "unknown";
}

/// The controller's configuration, as the host sends it (SI units; the
/// fields of tendon::ControllerConfig and the map's R, in float).
struct Config {
  std::uint8_t n = 0;    ///< joints
  std::uint8_t law = 0;  ///< 0: joint space (30), 1: tendon space (20)(21)
  float r[kMaxJoints][kMaxJoints + 1] = {};
  float f_min = 0, f_max = 0;
  float joint_kp[kMaxJoints] = {};
  float joint_kp_internal = 0, joint_kd = 0, tendon_kp = 0, tendon_kd = 0;
  float stiffness[kMaxJoints] = {};
  float ki = 0, integrator_limit = 0;
  float u_max = 0;
  std::uint8_t saturation = 0;  ///< 0: scale, 1: clamp
  float drive_limit = 0, back_emf = 0;
  float max_tension_reading = 0, max_velocity_reading = 0, max_angle_reading = 0;
  float fault_decay_time = 0, lock_gain = 0, slack_guard_gain = 0;
  float floor_dc_gain = 0, floor_stall_voltage = 0, floor_offset = 0;
  float dt = 0;
};

/// The target's answer to a configuration.
struct Ready {
  ConfigStatus status = ConfigStatus::ok;
  std::uint8_t detail = 0;  ///< the library's status code of the refusal (MapStatus, ...)
  std::uint8_t n = 0;
  std::uint8_t lost_limit = kLostTicksBeforeHold;
};

/// One tick's readings and reference.
struct Data {
  std::uint8_t n = 0;
  std::uint32_t seq = 0;  ///< the tick it belongs to
  std::uint8_t mode = 0;  ///< tendon::ControlMode: 0 stiffness (ref = q_d), 1 torque (ref = tau_d)
  float tension[kMaxJoints + 1] = {}, velocity[kMaxJoints + 1] = {};
  float angle[kMaxJoints] = {}, ref[kMaxJoints] = {};
};

/// The target's answer to a sync.
struct Reply {
  std::uint8_t n = 0;
  std::uint32_t tick = 0;
  LinkState link = LinkState::fresh;
  Lost lost = Lost::none;
  std::uint8_t status = 0;  ///< tendon::ControlStatus of the controller's tick (coast: the last one)
  float u[kMaxJoints + 1] = {};
  float alpha = 0, margin = 0;
  std::uint32_t instructions = 0;  ///< the controller's update(), counted on the target (0: it did not run)
};

/// What the target counted over the run.
struct End {
  std::uint32_t stack_bytes = 0;  ///< main stack's high-water mark (painted at start)
  std::uint32_t ticks = 0, fresh = 0, lost = 0, holds = 0;
  std::uint32_t missing = 0, corrupt_frames = 0, late_frames = 0, out_of_sequence = 0;
  /// The most instructions one tick took on the target in all (its bytes
  /// received and decoded, the controller, the reply encoded and sent),
  /// when the image counts them (Target::note_tick_cost); else 0.
  std::uint32_t tick_instructions_max = 0;
};

namespace detail {
inline bool joints_ok(int n) noexcept { return n >= 1 && n <= kMaxJoints; }
}  // namespace detail

// Encoders write a payload (room for link::kMaxPayload) and return its
// length; decoders return false unless the payload is exactly that message.

inline std::size_t encode(const Config& c, std::uint8_t* p) noexcept {
  link::Writer w(p);
  w.u8(static_cast<std::uint8_t>(Type::config));
  w.u8(c.n);
  w.u8(c.law);
  w.u8(c.saturation);
  const int n = detail::joints_ok(c.n) ? c.n : 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n + 1; ++i) w.f32(c.r[j][i]);
  w.f32(c.f_min);
  w.f32(c.f_max);
  for (int j = 0; j < n; ++j) w.f32(c.joint_kp[j]);
  for (int j = 0; j < n; ++j) w.f32(c.stiffness[j]);
  for (float v :
       {c.joint_kp_internal, c.joint_kd, c.tendon_kp, c.tendon_kd, c.ki, c.integrator_limit, c.u_max, c.drive_limit,
        c.back_emf, c.max_tension_reading, c.max_velocity_reading, c.max_angle_reading, c.fault_decay_time, c.lock_gain,
        c.slack_guard_gain, c.floor_dc_gain, c.floor_stall_voltage, c.floor_offset, c.dt})
    w.f32(v);
  return w.ok() ? w.size() : 0;
}

inline bool decode(const std::uint8_t* p, std::size_t len, Config& c) noexcept {
  link::Reader r(p, len);
  if (r.u8() != static_cast<std::uint8_t>(Type::config)) return false;
  c.n = r.u8();
  c.law = r.u8();
  c.saturation = r.u8();
  if (!detail::joints_ok(c.n)) return false;
  const int n = c.n;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n + 1; ++i) c.r[j][i] = r.f32();
  c.f_min = r.f32();
  c.f_max = r.f32();
  for (int j = 0; j < n; ++j) c.joint_kp[j] = r.f32();
  for (int j = 0; j < n; ++j) c.stiffness[j] = r.f32();
  float* const fields[] = {&c.joint_kp_internal,
                           &c.joint_kd,
                           &c.tendon_kp,
                           &c.tendon_kd,
                           &c.ki,
                           &c.integrator_limit,
                           &c.u_max,
                           &c.drive_limit,
                           &c.back_emf,
                           &c.max_tension_reading,
                           &c.max_velocity_reading,
                           &c.max_angle_reading,
                           &c.fault_decay_time,
                           &c.lock_gain,
                           &c.slack_guard_gain,
                           &c.floor_dc_gain,
                           &c.floor_stall_voltage,
                           &c.floor_offset,
                           &c.dt};
  for (float* f : fields) *f = r.f32();
  return r.done();
}

inline std::size_t encode(const Ready& m, std::uint8_t* p) noexcept {
  link::Writer w(p);
  w.u8(static_cast<std::uint8_t>(Type::ready));
  w.u8(static_cast<std::uint8_t>(m.status));
  w.u8(m.detail);
  w.u8(m.n);
  w.u8(m.lost_limit);
  return w.size();
}

inline bool decode(const std::uint8_t* p, std::size_t len, Ready& m) noexcept {
  link::Reader r(p, len);
  if (r.u8() != static_cast<std::uint8_t>(Type::ready)) return false;
  m.status = static_cast<ConfigStatus>(r.u8());
  m.detail = r.u8();
  m.n = r.u8();
  m.lost_limit = r.u8();
  return r.done();
}

inline std::size_t encode(const Data& m, std::uint8_t* p) noexcept {
  link::Writer w(p);
  w.u8(static_cast<std::uint8_t>(Type::data));
  w.u8(m.n);
  w.u32(m.seq);
  w.u8(m.mode);
  const int n = detail::joints_ok(m.n) ? m.n : 0;
  for (int i = 0; i < n + 1; ++i) w.f32(m.tension[i]);
  for (int i = 0; i < n + 1; ++i) w.f32(m.velocity[i]);
  for (int j = 0; j < n; ++j) w.f32(m.angle[j]);
  for (int j = 0; j < n; ++j) w.f32(m.ref[j]);
  return w.size();
}

inline bool decode(const std::uint8_t* p, std::size_t len, Data& m) noexcept {
  link::Reader r(p, len);
  if (r.u8() != static_cast<std::uint8_t>(Type::data)) return false;
  m.n = r.u8();
  m.seq = r.u32();
  m.mode = r.u8();
  if (!detail::joints_ok(m.n)) return false;
  const int n = m.n;
  for (int i = 0; i < n + 1; ++i) m.tension[i] = r.f32();
  for (int i = 0; i < n + 1; ++i) m.velocity[i] = r.f32();
  for (int j = 0; j < n; ++j) m.angle[j] = r.f32();
  for (int j = 0; j < n; ++j) m.ref[j] = r.f32();
  return r.done();
}

inline std::size_t encode_sync(std::uint32_t tick, std::uint8_t* p) noexcept {
  link::Writer w(p);
  w.u8(static_cast<std::uint8_t>(Type::sync));
  w.u32(tick);
  return w.size();
}

inline bool decode_sync(const std::uint8_t* p, std::size_t len, std::uint32_t& tick) noexcept {
  link::Reader r(p, len);
  if (r.u8() != static_cast<std::uint8_t>(Type::sync)) return false;
  tick = r.u32();
  return r.done();
}

inline std::size_t encode(const Reply& m, std::uint8_t* p) noexcept {
  link::Writer w(p);
  w.u8(static_cast<std::uint8_t>(Type::reply));
  w.u8(m.n);
  w.u32(m.tick);
  w.u8(static_cast<std::uint8_t>(m.link));
  w.u8(static_cast<std::uint8_t>(m.lost));
  w.u8(m.status);
  const int n = detail::joints_ok(m.n) ? m.n : 0;
  for (int i = 0; i < n + 1; ++i) w.f32(m.u[i]);
  w.f32(m.alpha);
  w.f32(m.margin);
  w.u32(m.instructions);
  return w.size();
}

inline bool decode(const std::uint8_t* p, std::size_t len, Reply& m) noexcept {
  link::Reader r(p, len);
  if (r.u8() != static_cast<std::uint8_t>(Type::reply)) return false;
  m.n = r.u8();
  m.tick = r.u32();
  m.link = static_cast<LinkState>(r.u8());
  m.lost = static_cast<Lost>(r.u8());
  m.status = r.u8();
  if (m.n > kMaxJoints) return false;  // 0: a target not configured
  for (int i = 0; i < m.n + 1; ++i) m.u[i] = r.f32();
  m.alpha = r.f32();
  m.margin = r.f32();
  m.instructions = r.u32();
  return r.done();
}

inline std::size_t encode_quit(std::uint8_t* p) noexcept {
  p[0] = static_cast<std::uint8_t>(Type::quit);
  return 1;
}

inline std::size_t encode(const End& m, std::uint8_t* p) noexcept {
  link::Writer w(p);
  w.u8(static_cast<std::uint8_t>(Type::end));
  for (std::uint32_t v : {m.stack_bytes, m.ticks, m.fresh, m.lost, m.holds, m.missing, m.corrupt_frames, m.late_frames,
                          m.out_of_sequence, m.tick_instructions_max})
    w.u32(v);
  return w.size();
}

inline bool decode(const std::uint8_t* p, std::size_t len, End& m) noexcept {
  link::Reader r(p, len);
  if (r.u8() != static_cast<std::uint8_t>(Type::end)) return false;
  std::uint32_t* const fields[] = {&m.stack_bytes,     &m.ticks,
                                   &m.fresh,           &m.lost,
                                   &m.holds,           &m.missing,
                                   &m.corrupt_frames,  &m.late_frames,
                                   &m.out_of_sequence, &m.tick_instructions_max};
  for (std::uint32_t* f : fields) *f = r.u32();
  return r.done();
}

/// The controller a PIL image runs, built from a Config: the map, its
/// exact TDA and the law, in float. The host's float reference run builds
/// the same from the same Config, so both run the same code on the same
/// numbers.
template <int N>
class Controller {
 public:
  using Scalar = float;
  using Joint = JointSpaceController<N, float>;
  using Tendon = TendonSpaceController<N, float>;
  using Input = ControllerInput<N, float>;
  using Reference = ControllerReference<N, float>;
  using Output = ControllerOutput<N, float>;
  using Tda = TensionDistribution<N, float>;

  /// Builds it; nothing, and why in `status` (and the library's code in
  /// `detail`), if the map, the limits or the configuration is refused.
  static std::optional<Controller> create(const Config& c, ConfigStatus& status, std::uint8_t& detail) noexcept {
    Controller out;
    status = out.configure(c, detail);
    if (status != ConfigStatus::ok) return std::nullopt;
    return out;
  }

  /// Builds it in place (a target's stack need not hold a second copy);
  /// on a refusal it holds no controller and update() must not be called.
  ConfigStatus configure(const Config& c, std::uint8_t& detail) noexcept {
    detail = 0;
    joint_.reset();
    tendon_.reset();
    if (c.n != N) return ConfigStatus::joints_not_supported;
    Eigen::Matrix<float, N, N + 1> r;
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N + 1; ++i) r(j, i) = c.r[j][i];
    MapStatus ms = MapStatus::ok;
    const auto map = TendonMap<N, float>::create(r, &ms);
    if (!map) {
      detail = static_cast<std::uint8_t>(ms);
      return ConfigStatus::map_refused;
    }
    const auto tda = Tda::create(*map, {c.f_min, c.f_max});
    if (!tda) return ConfigStatus::tda_refused;
    ControllerConfigStatus cs = ControllerConfigStatus::ok;
    if (c.law == 0) {
      typename Joint::Config jc;
      for (int j = 0; j < N; ++j) jc.gains.kp(j) = c.joint_kp[j];
      jc.gains.kp_internal = c.joint_kp_internal;
      jc.gains.kd = c.joint_kd;
      shared(c, jc);
      joint_ = Joint::create(*tda, jc, &cs);
    } else {
      typename Tendon::Config tc;
      tc.gains.kp = c.tendon_kp;
      tc.gains.kd = c.tendon_kd;
      shared(c, tc);
      tendon_ = Tendon::create(*tda, tc, &cs);
    }
    if (!joint_ && !tendon_) {
      detail = static_cast<std::uint8_t>(cs);
      return ConfigStatus::controller_refused;
    }
    return ConfigStatus::ok;
  }
  bool ready() const noexcept { return joint_.has_value() || tendon_.has_value(); }

  ControlStatus update(const Input& in, const Reference& ref, Output& out) noexcept {
    return joint_ ? joint_->update(in, ref, out) : tendon_->update(in, ref, out);
  }
  const Tda& tda() const noexcept { return joint_ ? joint_->tda() : tendon_->tda(); }
  const FloorSettings<float>& floor() const noexcept {
    return joint_ ? joint_->config().floor : tendon_->config().floor;
  }

 private:
  template <class Cfg>
  static void shared(const Config& c, Cfg& k) noexcept {
    for (int j = 0; j < N; ++j) k.stiffness.stiffness(j) = c.stiffness[j];
    k.stiffness.ki = c.ki;
    k.stiffness.integrator_limit = c.integrator_limit;
    k.safety.u_max = c.u_max;
    k.safety.saturation = c.saturation == 0 ? Saturation::scale : Saturation::clamp;
    k.safety.drive_limit = c.drive_limit;
    k.safety.back_emf = c.back_emf;
    k.safety.max_tension_reading = c.max_tension_reading;
    k.safety.max_velocity_reading = c.max_velocity_reading;
    k.safety.max_angle_reading = c.max_angle_reading;
    k.safety.fault_decay_time = c.fault_decay_time;
    k.safety.lock_gain = c.lock_gain;
    k.safety.slack_guard_gain = c.slack_guard_gain;
    k.floor.motor_dc_gain = c.floor_dc_gain;
    k.floor.stall_voltage = c.floor_stall_voltage;
    k.floor.offset = c.floor_offset;
    k.dt = c.dt;
  }

  std::optional<Joint> joint_;
  std::optional<Tendon> tendon_;
};

/// Counts the instructions of fn(context) (the target's timer under QEMU
/// -icount), or just calls it and returns 0.
using CountFn = std::uint32_t (*)(void (*fn)(void*), void* context);

/// The target's side of the link: frames in, frames out, one reply per
/// sync, the watchdog. It never waits: a tick (a sync) runs with what has
/// arrived since the previous one. A tick without a good data frame of its
/// own sequence number is lost; the first kLostTicksBeforeHold - 1 lost
/// ticks in a row repeat the last command (coast), from the
/// kLostTicksBeforeHold-th on the controller runs on no readings (all NaN),
/// which is its fault hold: the last good command decays to 0 V with the
/// configured fault_decay_time (the actuator lock needs velocity readings,
/// which a lost frame does not bring). The first good frame ends the hold:
/// the controller runs on it as on any tick. Bounded work per byte and per
/// tick; no heap.
class Target {
 public:
  /// `count` counts the controller's instructions, `stack` measures the
  /// stack's high-water mark for the end report (either may be null).
  explicit Target(CountFn count = nullptr, std::uint32_t (*stack)() = nullptr) noexcept
      : count_(count), stack_(stack) {}

  /// Takes one received byte. \return the length of the frame to send back
  /// (written into `out`, room for link::kMaxFrame), 0 if none
  std::size_t on_byte(std::uint8_t byte, std::uint8_t* out) noexcept {
    if (!rx_.push(byte)) return 0;
    if (rx_.status() != link::FrameStatus::ok) {
      ++end_.corrupt_frames;
      corrupt_since_sync_ = true;
      return 0;
    }
    const std::uint8_t* p = rx_.payload();
    const std::size_t len = rx_.length();
    switch (static_cast<Type>(p[0])) {
      case Type::config: return configure(p, len, out);
      case Type::data: {
        Data d;
        if (!decode(p, len, d) || d.n != n_) {
          ++end_.corrupt_frames;
          corrupt_since_sync_ = true;
          return 0;
        }
        if (ticked_ && before_or_at(d.seq, last_tick_)) {
          ++end_.late_frames;  // its tick is past: delayed, dropped
          late_since_sync_ = true;
          return 0;
        }
        // Keep the frame of the next tick; of frames numbered later, the
        // newest (which out_of_sequence reports if the next one never comes).
        const std::uint32_t next = last_tick_ + 1u;
        if (!have_data_ || (data_.seq != next && (d.seq == next || before_or_at(data_.seq, d.seq)))) data_ = d;
        have_data_ = true;
        return 0;
      }
      case Type::sync: {
        std::uint32_t tick = 0;
        if (!decode_sync(p, len, tick)) return 0;
        return run_tick(tick, out);
      }
      case Type::quit: {
        if (stack_ != nullptr) end_.stack_bytes = stack_();
        std::uint8_t payload[link::kMaxPayload];
        return link::encode_frame(payload, encode(end_, payload), out);
      }
      default: return 0;
    }
  }

  /// The counters so far.
  const End& counters() const noexcept { return end_; }
  /// The image's count of one whole tick, for End::tick_instructions_max.
  void note_tick_cost(std::uint32_t instructions) noexcept {
    if (instructions > end_.tick_instructions_max) end_.tick_instructions_max = instructions;
  }

 private:
  template <int N>
  struct Slot {
    Controller<N> c;
    typename Controller<N>::Input in;
    typename Controller<N>::Reference ref;
    typename Controller<N>::Output out;
    ControlStatus status = ControlStatus::ok;
  };

  std::size_t configure(const std::uint8_t* p, std::size_t len, std::uint8_t* out) noexcept {
    Config c;
    Ready r;
    n_ = 0;
    if (!decode(p, len, c)) {
      r.status = ConfigStatus::bad_message;
    } else {
      switch (c.n) {
        case 1: build(s1_, c, r); break;
        case 2: build(s2_, c, r); break;
        case 3: build(s3_, c, r); break;
        case 4: build(s4_, c, r); break;
        default: r.status = ConfigStatus::joints_not_supported;
      }
      if (r.status == ConfigStatus::ok) {
        n_ = c.n;
        dt_ = c.dt;
      }
    }
    r.n = n_;
    have_data_ = false;
    corrupt_since_sync_ = false;
    late_since_sync_ = false;
    ticked_ = false;
    holding_ = false;
    ran_ = false;
    lost_run_ = 0;
    end_ = End{};
    std::uint8_t payload[link::kMaxPayload];
    return link::encode_frame(payload, encode(r, payload), out);
  }

  template <int N>
  static void build(Slot<N>& s, const Config& c, Ready& r) noexcept {
    r.status = s.c.configure(c, r.detail);
    s.out = typename Controller<N>::Output{};
    s.status = ControlStatus::ok;
  }

  template <int N>
  static void thunk(void* slot) {
    auto* s = static_cast<Slot<N>*>(slot);
    s->status = s->c.update(s->in, s->ref, s->out);
  }

  template <int N>
  void tick_with(Slot<N>& s, Reply& r, bool fresh, std::uint32_t tick) noexcept {
    if (fresh) {
      for (int i = 0; i < N + 1; ++i) {
        s.in.tension(i) = data_.tension[i];
        s.in.actuator_velocity(i) = data_.velocity[i];
      }
      for (int j = 0; j < N; ++j) s.in.joint_angle(j) = data_.angle[j];
      s.ref.mode = data_.mode == 0 ? ControlMode::stiffness : ControlMode::torque;
      for (int j = 0; j < N; ++j) {
        if (s.ref.mode == ControlMode::stiffness) {
          s.ref.q_d(j) = data_.ref[j];
        } else {
          s.ref.tau_d(j) = data_.ref[j];
        }
      }
    } else if (r.link == LinkState::held) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      s.in.tension.setConstant(nan);
      s.in.actuator_velocity.setConstant(nan);
      s.in.joint_angle.setConstant(nan);
    }
    if (r.link != LinkState::coast) {
      // The time since the controller last ran: coasting ticks and skipped
      // syncs pass without it (ControllerInput::interval; 0 = one period).
      const std::uint32_t periods = ran_ ? tick - last_run_ : 1u;
      s.in.interval = periods > 1u ? static_cast<float>(periods) * dt_ : 0.0f;
      ran_ = true;
      last_run_ = tick;
      if (count_ != nullptr) {
        r.instructions = count_(&thunk<N>, &s);
      } else {
        thunk<N>(&s);
      }
    }
    r.status = static_cast<std::uint8_t>(s.status);
    for (int i = 0; i < N + 1; ++i) r.u[i] = s.out.u(i);
    r.alpha = s.out.tda.alpha;
    r.margin = s.out.margin;
  }

  // a <= b for sequence numbers that may wrap (32 bits: 49.7 days at 1 kHz).
  static bool before_or_at(std::uint32_t a, std::uint32_t b) noexcept { return static_cast<std::int32_t>(a - b) <= 0; }

  std::size_t run_tick(std::uint32_t tick, std::uint8_t* out) noexcept {
    Reply r;
    r.n = n_;
    r.tick = tick;
    ++end_.ticks;
    // Syncs that never came (ticks the host skipped): lost, as timer ticks
    // with no frame would be; the controller's clock learns of the gap.
    if (ticked_ && !before_or_at(tick, last_tick_ + 1u)) {
      const std::uint32_t gap = tick - last_tick_ - 1u;
      end_.lost += gap;
      end_.missing += gap;
      end_.ticks += gap;
      if (gap >= static_cast<std::uint32_t>(kLostTicksBeforeHold)) {
        if (!holding_) ++end_.holds;
        lost_run_ = kLostTicksBeforeHold;
        holding_ = true;
      } else {
        lost_run_ += static_cast<int>(gap);
      }
    }
    const bool fresh = have_data_ && data_.seq == tick;
    if (fresh) {
      lost_run_ = 0;
      ++end_.fresh;
      r.link = LinkState::fresh;
    } else {
      if (have_data_ && before_or_at(data_.seq, tick)) {
        r.lost = Lost::late;
        ++end_.late_frames;
      } else if (have_data_) {
        r.lost = Lost::out_of_sequence;
        ++end_.out_of_sequence;
      } else if (late_since_sync_) {
        r.lost = Lost::late;
      } else if (corrupt_since_sync_) {
        r.lost = Lost::corrupt;
      } else {
        r.lost = Lost::missing;
        ++end_.missing;
      }
      ++end_.lost;
      if (lost_run_ < kLostTicksBeforeHold) ++lost_run_;
      if (lost_run_ > kLostTicksBeforeHold) lost_run_ = kLostTicksBeforeHold;
      if (lost_run_ == kLostTicksBeforeHold && !holding_) ++end_.holds;
      r.link = lost_run_ >= kLostTicksBeforeHold ? LinkState::held : LinkState::coast;
    }
    holding_ = r.link == LinkState::held;
    have_data_ = false;
    corrupt_since_sync_ = false;
    late_since_sync_ = false;
    ticked_ = true;
    last_tick_ = tick;
    switch (n_) {
      case 1: tick_with(s1_, r, fresh, tick); break;
      case 2: tick_with(s2_, r, fresh, tick); break;
      case 3: tick_with(s3_, r, fresh, tick); break;
      case 4: tick_with(s4_, r, fresh, tick); break;
      default: r.link = LinkState::held; break;  // not configured: no command
    }
    std::uint8_t payload[link::kMaxPayload];
    return link::encode_frame(payload, encode(r, payload), out);
  }

  CountFn count_;
  std::uint32_t (*stack_)();
  link::FrameReceiver rx_;
  std::uint8_t n_ = 0;
  Data data_;
  bool have_data_ = false, corrupt_since_sync_ = false, late_since_sync_ = false, holding_ = false;
  bool ticked_ = false;          // a sync has come since the configuration
  std::uint32_t last_tick_ = 0;  // the last sync's tick
  bool ran_ = false;             // the controller has run since the configuration
  std::uint32_t last_run_ = 0;   // the tick it last ran
  float dt_ = 0.001f;            // its period [s]
  int lost_run_ = 0;
  End end_;
  Slot<1> s1_;
  Slot<2> s2_;
  Slot<3> s3_;
  Slot<4> s4_;
};

}  // namespace tendon::pil
