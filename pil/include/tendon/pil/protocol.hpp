#pragma once
/// \file
/// The messages of the processor-in-the-loop link between `tendon-sim pil`
/// (the host: plant, sensors, drives) and a target that runs the
/// controller (the fw_pil image of tests/firmware/pil/, or a board of
/// your own with target.hpp), carried in link.hpp's frames (docs/firmware.md, "Processor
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

#include "tendon/pil/link.hpp"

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

}  // namespace tendon::pil
