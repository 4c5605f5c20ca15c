#pragma once
/// \file
/// The target's side of a processor-in-the-loop link (docs/firmware.md,
/// "Processor in the loop"): bytes in, frames out, one reply per sync, and
/// the watchdog that coasts and then holds over lost ticks. Board-neutral:
/// the image feeds it the bytes its UART receives and sends what it
/// returns; the instruction counter and the stack gauge are the image's,
/// passed in. Target code (and the host's tests); no heap, no exceptions.

#include <cstddef>
#include <cstdint>
#include <limits>

#include "tendon/pil/controller.hpp"
#include "tendon/pil/link.hpp"
#include "tendon/pil/protocol.hpp"

namespace tendon::pil {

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
      case Type::arms: {
        Arms a;
        if (!decode(p, len, a)) {
          ++end_.corrupt_frames;
          return 0;
        }
        arms_[a.term - 1] = a;
        arms_received_ = static_cast<std::uint8_t>(arms_received_ | (1u << (a.term - 1)));
        return 0;
      }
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
    const bool decoded = decode(p, len, c);  // arm_order <= kMaxArmOrder when decoded
    // The arms' terms 1..arm_order must have arrived since the last
    // configuration; whatever arrived is this one's only.
    const unsigned terms = decoded ? (1u << c.arm_order) - 1u : 0u;
    const bool arms_here = (arms_received_ & terms) == terms;
    arms_received_ = 0;
    if (!decoded) {
      r.status = ConfigStatus::bad_message;
    } else if (!arms_here) {
      r.status = ConfigStatus::arms_missing;
    } else {
      const Arms* a = c.arm_order > 0 ? arms_ : nullptr;
      switch (c.n) {
        case 1: build(s1_, c, a, r, dt_); break;
        case 2: build(s2_, c, a, r, dt_); break;
        case 3: build(s3_, c, a, r, dt_); break;
        case 4: build(s4_, c, a, r, dt_); break;
        default: r.status = ConfigStatus::joints_not_supported;
      }
      if (r.status == ConfigStatus::ok) {
        n_ = c.n;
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
  static void build(Slot<N>& s, const Config& c, const Arms* arms, Ready& r, float& dt) noexcept {
    r.status = s.c.configure(c, r.detail, arms);
    if (r.status == ConfigStatus::ok) dt = s.c.dt();
    s.out = typename Controller<N>::Output{};
    s.status = ControlStatus::ok;
  }

  // The controller's tick, as counted: which update() (constant arms or
  // the pose's) is chosen outside, so that the count is the law's alone.
  template <int N, bool AtPose>
  static void thunk(void* slot) {
    auto* s = static_cast<Slot<N>*>(slot);
    s->status = AtPose ? s->c.update_at_pose(s->in, s->ref, s->out) : s->c.update_constant(s->in, s->ref, s->out);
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
      void (*const run)(void*) = s.c.arms() ? &thunk<N, true> : &thunk<N, false>;
      if (count_ != nullptr) {
        r.instructions = count_(run, &s);
      } else {
        run(&s);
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
  Arms arms_[kMaxArmOrder];         // the terms received since the last configuration
  std::uint8_t arms_received_ = 0;  // which: bit t - 1 for term t
  Slot<1> s1_;
  Slot<2> s2_;
  Slot<3> s3_;
  Slot<4> s4_;
};

}  // namespace tendon::pil
