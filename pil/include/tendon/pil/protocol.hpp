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
  arms = 'M',    ///< host: one term of moment arms that change with the pose (before its config)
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
  controller_refused,
  arms_missing  ///< Config::arm_order terms, but not each of them arrived (as Arms frames) before it
};

constexpr const char* to_string(ConfigStatus s) noexcept {
  switch (s) {
    case ConfigStatus::ok: return "ok";
    case ConfigStatus::bad_message: return "bad_message";
    case ConfigStatus::joints_not_supported: return "joints_not_supported";
    case ConfigStatus::map_refused: return "map_refused";
    case ConfigStatus::tda_refused: return "tda_refused";
    case ConfigStatus::controller_refused: return "controller_refused";
    case ConfigStatus::arms_missing: return "arms_missing";
  }
  return "unknown";
}

/// Values a Config's settings hold at most: the law's table
/// (tendon::ControllerConfig::fields()) with every per-joint field at
/// kMaxJoints, for either law (controller.hpp checks the bound); at most
/// 42 fit a frame (link::kMaxPayload) beside a map of kMaxJoints.
inline constexpr int kMaxSettings = 42;

/// The highest degree of a moment arm's polynomial in its joint's angle
/// that the link carries (the finger file's, tendon-sim's).
inline constexpr int kMaxArmOrder = 3;

/// The controller's configuration, as the host sends it (SI units, in
/// float): the finger's map R and tension limits, and the law's
/// configuration as the values of its settings table in the table's order
/// (a scalar one value, a per-joint field n values, a choice the number of
/// its enumerator). controller.hpp's pack() writes them and unpack() reads
/// them, both walking the one table, so a field added to the table travels
/// without an edit here. Moment arms that change with the pose travel as
/// `arm_order` Arms frames sent before the Config; `r` is then R at q = 0.
struct Config {
  static constexpr Type type = Type::config;
  std::uint8_t n = 0;          ///< joints
  std::uint8_t law = 0;        ///< 0: joint space (30), 1: tendon space (20)(21)
  std::uint8_t arm_order = 0;  ///< 0: constant arms r; k: the arms' degree, terms 1..k in Arms frames
  float r[kMaxJoints][kMaxJoints + 1] = {};
  float f_min = 0, f_max = 0;
  std::uint8_t settings_count = 0;  ///< values used in `settings`
  float settings[kMaxSettings] = {};
};

/// One term of moment arms that change with the pose (tendon::PoseMap):
/// c[j][i] multiplies q_j^term in R_ji [m/rad^term], and the joint range
/// [rad] the map is checked over (the same in every term). The host sends
/// terms 1..Config::arm_order before the Config; the target takes no
/// answer for them and keeps them for the next Config only.
struct Arms {
  static constexpr Type type = Type::arms;
  std::uint8_t n = 0;
  std::uint8_t term = 0;  ///< 1..kMaxArmOrder
  float c[kMaxJoints][kMaxJoints + 1] = {};
  float q_min[kMaxJoints] = {}, q_max[kMaxJoints] = {};
};

/// The target's answer to a configuration.
struct Ready {
  static constexpr Type type = Type::ready;
  ConfigStatus status = ConfigStatus::ok;
  std::uint8_t detail = 0;  ///< the library's status code of the refusal (MapStatus, ...)
  std::uint8_t n = 0;
  std::uint8_t lost_limit = kLostTicksBeforeHold;
};

/// One tick's readings and reference.
struct Data {
  static constexpr Type type = Type::data;
  std::uint8_t n = 0;
  std::uint32_t seq = 0;  ///< the tick it belongs to
  std::uint8_t mode = 0;  ///< tendon::ControlMode: 0 stiffness (ref = q_d), 1 torque (ref = tau_d)
  float tension[kMaxJoints + 1] = {}, velocity[kMaxJoints + 1] = {};
  float angle[kMaxJoints] = {}, ref[kMaxJoints] = {};
};

/// The target's answer to a sync.
struct Reply {
  static constexpr Type type = Type::reply;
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
  static constexpr Type type = Type::end;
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
template <Type>
struct Type_ {};

// Each message's layout, after its type byte: one function that a
// link::Writer walks to encode and a link::Reader to decode (M is the
// message, const when written). Encoders write a payload (room for
// link::kMaxPayload) and return its length (0 if it does not fit);
// decoders return false unless the payload is exactly that message.

template <class Io, class M>
void layout(Io& io, M& c, Type_<Type::config>) noexcept {
  io.fields(c.n, c.law, c.arm_order, c.settings_count);
  if (!detail::joints_ok(c.n) || c.settings_count > kMaxSettings || c.arm_order > kMaxArmOrder) return io.fail();
  for (int j = 0; j < c.n; ++j) io.array(c.r[j], c.n + 1);
  io.fields(c.f_min, c.f_max);
  io.array(c.settings, c.settings_count);
}

template <class Io, class M>
void layout(Io& io, M& a, Type_<Type::arms>) noexcept {
  io.fields(a.n, a.term);
  if (!detail::joints_ok(a.n) || a.term < 1 || a.term > kMaxArmOrder) return io.fail();
  for (int j = 0; j < a.n; ++j) io.array(a.c[j], a.n + 1);
  io.array(a.q_min, a.n);
  io.array(a.q_max, a.n);
}

template <class Io, class M>
void layout(Io& io, M& m, Type_<Type::ready>) noexcept {
  io.fields(m.status, m.detail, m.n, m.lost_limit);
}

template <class Io, class M>
void layout(Io& io, M& m, Type_<Type::data>) noexcept {
  io.fields(m.n, m.seq, m.mode);
  if (!detail::joints_ok(m.n)) return io.fail();
  io.array(m.tension, m.n + 1);
  io.array(m.velocity, m.n + 1);
  io.array(m.angle, m.n);
  io.array(m.ref, m.n);
}

template <class Io, class M>
void layout(Io& io, M& m, Type_<Type::reply>) noexcept {
  io.fields(m.n, m.tick, m.link, m.lost, m.status);
  if (m.n > kMaxJoints) return io.fail();  // 0: a target not configured
  io.array(m.u, m.n + 1);
  io.fields(m.alpha, m.margin, m.instructions);
}

template <class Io, class M>
void layout(Io& io, M& m, Type_<Type::end>) noexcept {
  io.fields(m.stack_bytes, m.ticks, m.fresh, m.lost, m.holds, m.missing, m.corrupt_frames, m.late_frames,
            m.out_of_sequence, m.tick_instructions_max);
}

template <class M>
std::size_t encode_as(const M& m, std::uint8_t* p) noexcept {
  link::Writer w(p);
  w.u8(static_cast<std::uint8_t>(M::type));
  layout(w, m, Type_<M::type>{});
  return w.ok() ? w.size() : 0;
}

template <class M>
bool decode_as(const std::uint8_t* p, std::size_t len, M& m) noexcept {
  link::Reader r(p, len);
  if (r.u8() != static_cast<std::uint8_t>(M::type)) return false;
  layout(r, m, Type_<M::type>{});
  return r.done();
}
}  // namespace detail

inline std::size_t encode(const Config& m, std::uint8_t* p) noexcept { return detail::encode_as(m, p); }
inline bool decode(const std::uint8_t* p, std::size_t len, Config& m) noexcept { return detail::decode_as(p, len, m); }
inline std::size_t encode(const Arms& m, std::uint8_t* p) noexcept { return detail::encode_as(m, p); }
inline bool decode(const std::uint8_t* p, std::size_t len, Arms& m) noexcept { return detail::decode_as(p, len, m); }
inline std::size_t encode(const Ready& m, std::uint8_t* p) noexcept { return detail::encode_as(m, p); }
inline bool decode(const std::uint8_t* p, std::size_t len, Ready& m) noexcept { return detail::decode_as(p, len, m); }
inline std::size_t encode(const Data& m, std::uint8_t* p) noexcept { return detail::encode_as(m, p); }
inline bool decode(const std::uint8_t* p, std::size_t len, Data& m) noexcept { return detail::decode_as(p, len, m); }
inline std::size_t encode(const Reply& m, std::uint8_t* p) noexcept { return detail::encode_as(m, p); }
inline bool decode(const std::uint8_t* p, std::size_t len, Reply& m) noexcept { return detail::decode_as(p, len, m); }
inline std::size_t encode(const End& m, std::uint8_t* p) noexcept { return detail::encode_as(m, p); }
inline bool decode(const std::uint8_t* p, std::size_t len, End& m) noexcept { return detail::decode_as(p, len, m); }

/// The sync frame: the tick that is due.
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

inline std::size_t encode_quit(std::uint8_t* p) noexcept {
  p[0] = static_cast<std::uint8_t>(Type::quit);
  return 1;
}

}  // namespace tendon::pil
