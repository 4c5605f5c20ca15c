// The processor-in-the-loop link (tendon::pil: tendon/pil/link.hpp, protocol.hpp, target.hpp): the
// CRC against its published check value, COBS against its published
// examples, frames under every single-byte corruption, the messages, and
// the target's tick and watchdog against the same controller run directly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <type_traits>
#include <vector>

#include <tendon/pil.hpp>
#include <tendon/presets.hpp>

namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes cobs(const Bytes& in) {
  Bytes out(tendon::pil::link::cobs_max_encoded(in.size()));
  out.resize(tendon::pil::link::cobs_encode(in.data(), in.size(), out.data()));
  return out;
}

TEST(Link, Crc16MatchesTheCatalogueCheckValue) {
  const char* check = "123456789";
  // CRC-16/CCITT-FALSE (CRC-16/IBM-3740): check = 0x29B1.
  EXPECT_EQ(tendon::pil::link::crc16(reinterpret_cast<const std::uint8_t*>(check), 9), 0x29B1u);
  EXPECT_EQ(tendon::pil::link::crc16(nullptr, 0), 0xFFFFu);
}

TEST(Link, CobsGivesThePublishedEncodings) {
  EXPECT_EQ(cobs({0x00}), (Bytes{0x01, 0x01}));
  EXPECT_EQ(cobs({0x00, 0x00}), (Bytes{0x01, 0x01, 0x01}));
  EXPECT_EQ(cobs({0x11, 0x22, 0x00, 0x33}), (Bytes{0x03, 0x11, 0x22, 0x02, 0x33}));
  EXPECT_EQ(cobs({0x11, 0x22, 0x33, 0x44}), (Bytes{0x05, 0x11, 0x22, 0x33, 0x44}));
  EXPECT_EQ(cobs({0x11, 0x00, 0x00, 0x00}), (Bytes{0x02, 0x11, 0x01, 0x01, 0x01}));
  // 254 non-zero bytes: one full block (code 0xFF), then the empty last one.
  const Bytes ones(254, 0x01);
  Bytes want(256, 0x01);
  want.front() = 0xFF;
  EXPECT_EQ(cobs(ones), want);
}

TEST(Link, CobsRoundTripsAndNeverWritesAZero) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    Bytes in(rng() % 600);
    for (auto& b : in) b = rng() % 3 == 0 ? 0 : static_cast<std::uint8_t>(rng());
    const Bytes enc = cobs(in);
    for (std::uint8_t b : enc) ASSERT_NE(b, 0);
    Bytes dec(in.size() + 1);
    const int n = tendon::pil::link::cobs_decode(enc.data(), enc.size(), dec.data(), dec.size());
    ASSERT_EQ(n, static_cast<int>(in.size()));
    dec.resize(in.size());
    EXPECT_EQ(dec, in);
  }
}

Bytes frame_of(const Bytes& payload) {
  Bytes f(tendon::pil::link::kMaxFrame);
  f.resize(tendon::pil::link::encode_frame(payload.data(), payload.size(), f.data()));
  return f;
}

TEST(Link, EverySingleByteCorruptionIsCaughtAndTheNextFrameIsRead) {
  const Bytes payload = {'D', 0, 1, 2, 0, 0, 250, 17, 0, 9};
  const Bytes good = frame_of(payload);
  ASSERT_EQ(good.back(), 0);
  for (std::size_t i = 0; i + 1 < good.size(); ++i) {
    for (int flip : {0x01, 0x20, 0x80, 0xFF}) {
      Bytes bad = good;
      if ((bad[i] ^ flip) == 0) continue;  // a new delimiter is a framing change, not a corruption
      bad[i] = static_cast<std::uint8_t>(bad[i] ^ flip);
      tendon::pil::link::FrameReceiver rx;
      int ended = 0;
      for (std::uint8_t b : bad) ended += rx.push(b) ? 1 : 0;
      ASSERT_EQ(ended, 1);
      EXPECT_NE(rx.status(), tendon::pil::link::FrameStatus::ok) << "byte " << i << " ^ " << int(flip);
      for (std::size_t k = 0; k + 1 < good.size(); ++k) ASSERT_FALSE(rx.push(good[k]));
      ASSERT_TRUE(rx.push(0));
      ASSERT_EQ(rx.status(), tendon::pil::link::FrameStatus::ok);
      EXPECT_EQ(Bytes(rx.payload(), rx.payload() + rx.length()), payload);
    }
  }
}

TEST(Link, AnOverlongFrameIsRefusedAndTheReceiverResynchronises) {
  tendon::pil::link::FrameReceiver rx;
  for (std::size_t i = 0; i < 3 * tendon::pil::link::kMaxFrame; ++i) ASSERT_FALSE(rx.push(0x55));
  ASSERT_TRUE(rx.push(0));
  EXPECT_EQ(rx.status(), tendon::pil::link::FrameStatus::overflow);
  for (std::uint8_t b : frame_of({'S', 1, 2, 3, 4})) rx.push(b);
  EXPECT_EQ(rx.status(), tendon::pil::link::FrameStatus::ok);
}

TEST(Pil, MessagesRoundTripAndTruncatedOnesAreRefused) {
  tendon::pil::Data d;
  d.n = 3;
  d.seq = 0x01020304u;
  d.mode = 1;
  for (int i = 0; i < 4; ++i) {
    d.tension[i] = 10.5f + static_cast<float>(i);
    d.velocity[i] = -0.25f * static_cast<float>(i);
  }
  for (int j = 0; j < 3; ++j) {
    d.angle[j] = 0.1f * static_cast<float>(j);
    d.ref[j] = -1e-3f * static_cast<float>(j);
  }
  std::uint8_t p[tendon::pil::link::kMaxPayload];
  const std::size_t n = encode(d, p);
  tendon::pil::Data e;
  ASSERT_TRUE(decode(p, n, e));
  EXPECT_EQ(e.seq, d.seq);
  EXPECT_EQ(e.mode, d.mode);
  EXPECT_EQ(std::memcmp(e.tension, d.tension, sizeof d.tension), 0);
  EXPECT_EQ(std::memcmp(e.angle, d.angle, sizeof d.angle), 0);
  EXPECT_EQ(std::memcmp(e.ref, d.ref, sizeof d.ref), 0);
  EXPECT_FALSE(decode(p, n - 1, e));
  tendon::pil::End end;
  end.stack_bytes = 1;
  end.late_frames = 7;
  const std::size_t m = encode(end, p);
  tendon::pil::End end2;
  ASSERT_TRUE(decode(p, m, end2));
  EXPECT_EQ(end2.late_frames, 7u);
  EXPECT_FALSE(decode(p, m, e));  // another message's payload
}

// The R2 index finger under the joint-space law, as a host would send it.
tendon::pil::Config r2_config() {
  tendon::pil::Config c;
  c.n = 3;
  c.law = 0;
  const auto r = tendon::presets::r2_index_radii<float>();
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 4; ++i) c.r[j][i] = r(j, i);
  c.f_min = 8.9f;
  c.f_max = 178.0f;
  tendon::JointSpaceController<3, float>::Config k;
  k.gains.kp.setConstant(8529.0f);
  k.gains.kp_internal = 0.27f;
  k.gains.kd = 320.0f;
  k.stiffness.k << 0.3f, 0.2f, 0.2f;
  k.safety.u_max = 24.0f;
  k.safety.fault_decay_time = 0.02f;
  k.dt = 0.001f;
  tendon::pil::pack(k, c);
  return c;
}

// Sets every value of a configuration to a different number (choices to
// their last enumerator), in the table's order.
template <class Cfg>
void number_every_field(Cfg& k) {
  float next = 1.0f;
  tendon::for_each_field(k, [&](const tendon::FieldInfo&, auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_enum_v<T>) {
      v = static_cast<T>(1);
    } else if constexpr (std::is_arithmetic_v<T>) {
      v = next++;
    } else {
      for (Eigen::Index j = 0; j < v.size(); ++j) v(j) = next++;
    }
  });
}

// Every field of the law's configuration crosses the wire (both laws, in
// the table's order), and a message that does not hold exactly one
// configuration of the law is refused.
template <class Cfg>
void expect_the_configuration_crosses_the_wire(std::uint8_t law) {
  Cfg sent;
  number_every_field(sent);
  tendon::pil::Config c = r2_config();
  c.law = law;
  tendon::pil::pack(sent, c);
  std::uint8_t p[tendon::pil::link::kMaxPayload];
  const std::size_t n = encode(c, p);
  ASSERT_GT(n, 0u);
  tendon::pil::Config d;
  ASSERT_TRUE(decode(p, n, d));
  EXPECT_FALSE(decode(p, n - 1, d));
  ASSERT_TRUE(decode(p, n, d));
  Cfg got;
  ASSERT_TRUE(tendon::pil::unpack(d, got));
  int fields = 0;
  tendon::for_each_field(sent, [&](const tendon::FieldInfo& f, const auto& a) {
    int index = 0;
    tendon::for_each_field(got, [&](const tendon::FieldInfo&, const auto& b) {
      if constexpr (std::is_same_v<decltype(a), decltype(b)>) {
        if (index == fields) {
          EXPECT_TRUE(a == b) << f.block << "." << f.name;
        }
      }
      ++index;
    });
    ++fields;
  });
  EXPECT_EQ(d.settings_count, tendon::pil::settings_values<Cfg>());
  tendon::pil::Config shorter = d;
  --shorter.settings_count;
  EXPECT_FALSE(tendon::pil::unpack(shorter, got));
  tendon::pil::Config bad_choice = d;
  int at = 0;
  tendon::for_each_field(sent, [&](const tendon::FieldInfo&, const auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_enum_v<T>) {
      bad_choice.settings[at] = 99.0f;  // no enumerator
    }
    at += tendon::pil::detail::values_of<T>();
  });
  EXPECT_FALSE(tendon::pil::unpack(bad_choice, got));
}

TEST(Pil, EveryFieldOfEitherLawsConfigurationCrossesTheWire) {
  expect_the_configuration_crosses_the_wire<tendon::JointSpaceController<3, float>::Config>(0);
  expect_the_configuration_crosses_the_wire<tendon::TendonSpaceController<3, float>::Config>(1);
}

// A host's end of the link to a Target, byte by byte.
class Link {
 public:
  Link() { feed_payload(payload_of(r2_config())); }

  template <class M>
  static Bytes payload_of(const M& m) {
    Bytes p(tendon::pil::link::kMaxPayload);
    p.resize(encode(m, p.data()));
    return p;
  }
  void feed(const Bytes& frame) {
    for (std::uint8_t b : frame) {
      std::uint8_t out[tendon::pil::link::kMaxFrame];
      const std::size_t n = target.on_byte(b, out);
      if (n > 0) answers.emplace_back(out, out + n);
    }
  }
  void feed_payload(const Bytes& p) { feed(frame_of(p)); }
  void sync(std::uint32_t k) {
    Bytes p(8);
    p.resize(tendon::pil::encode_sync(k, p.data()));
    feed_payload(p);
  }
  template <class M>
  M last() {
    EXPECT_FALSE(answers.empty());
    tendon::pil::link::FrameReceiver rx;
    for (std::uint8_t b : answers.back()) rx.push(b);
    M m;
    EXPECT_TRUE(decode(rx.payload(), rx.length(), m));
    return m;
  }

  tendon::pil::Target target;
  std::vector<Bytes> answers;
};

tendon::pil::Data data_of(std::uint32_t k, const tendon::ControllerInput<3, float>& in, float q_d) {
  tendon::pil::Data d;
  d.n = 3;
  d.seq = k;
  for (int i = 0; i < 4; ++i) {
    d.tension[i] = in.tension(i);
    d.velocity[i] = in.actuator_velocity(i);
  }
  for (int j = 0; j < 3; ++j) {
    d.angle[j] = in.joint_angle(j);
    d.ref[j] = q_d;
  }
  return d;
}

TEST(Pil, TheTargetRunsTheControllerCoastsThenHoldsAndResumes) {
  Link link;
  ASSERT_EQ(link.last<tendon::pil::Ready>().status, tendon::pil::ConfigStatus::ok);
  tendon::pil::ConfigStatus cs;
  std::uint8_t detail;
  auto twin = tendon::pil::Controller<3>::create(r2_config(), cs, detail);
  ASSERT_TRUE(twin);
  tendon::ControllerInput<3, float> in;
  tendon::ControllerReference<3, float> ref;
  tendon::ControllerOutput<3, float> out;
  const float nan = std::nanf("");
  tendon::ControllerInput<3, float> none;
  none.tension.setConstant(nan);
  none.actuator_velocity.setConstant(nan);
  none.joint_angle.setConstant(nan);
  float u_last[4] = {};
  auto readings = [&](std::uint32_t k) {
    for (int i = 0; i < 4; ++i) {
      in.tension(i) = 20.0f + static_cast<float>(i) + 0.01f * static_cast<float>(k);
      in.actuator_velocity(i) = 1e-3f * static_cast<float>(i);
    }
    for (int j = 0; j < 3; ++j) in.joint_angle(j) = 0.002f * static_cast<float>(k);
    ref.q_d.setConstant(0.3f);
  };
  auto fresh_tick = [&](std::uint32_t k) {
    readings(k);
    link.feed_payload(Link::payload_of(data_of(k, in, 0.3f)));
    link.sync(k);
    const auto r = link.last<tendon::pil::Reply>();
    (void)twin->update(in, ref, out);
    EXPECT_EQ(r.tick, k);
    EXPECT_EQ(r.link, tendon::pil::LinkState::fresh);
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(r.u[i], out.u(i)) << "tick " << k;  // the same code on the same numbers
      u_last[i] = r.u[i];
    }
  };
  for (std::uint32_t k = 0; k < 10; ++k) fresh_tick(k);
  // Ticks 10 and 11 lost: the last command again.
  for (std::uint32_t k = 10; k < 12; ++k) {
    link.sync(k);
    const auto r = link.last<tendon::pil::Reply>();
    EXPECT_EQ(r.link, tendon::pil::LinkState::coast);
    EXPECT_EQ(r.lost, tendon::pil::Lost::missing);
    EXPECT_EQ(r.instructions, 0u);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(r.u[i], u_last[i]);
  }
  // From the third lost tick on: the fault hold, the command decaying with
  // fault_decay_time (20 ms) over the time since the controller last ran
  // (three periods at the first held tick: it did not run while coasting).
  for (std::uint32_t k = 12; k < 15; ++k) {
    link.sync(k);
    const auto r = link.last<tendon::pil::Reply>();
    none.interval = k == 12 ? 0.003f : 0.0f;
    const float decay = std::exp((k == 12 ? -0.003f : -0.001f) / 0.02f);
    (void)twin->update(none, ref, out);
    EXPECT_EQ(r.link, tendon::pil::LinkState::held);
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(r.u[i], out.u(i));
      EXPECT_NEAR(r.u[i], u_last[i] * decay, 1e-5f * std::abs(u_last[i]) + 1e-6f);
      u_last[i] = r.u[i];
    }
  }
  // Good frames return: the controller runs on them again, its status ok.
  for (std::uint32_t k = 15; k < 20; ++k) fresh_tick(k);
  EXPECT_EQ(link.last<tendon::pil::Reply>().status, static_cast<std::uint8_t>(tendon::ControlStatus::ok));
  const tendon::pil::End& c = link.target.counters();
  EXPECT_EQ(c.ticks, 20u);
  EXPECT_EQ(c.fresh, 15u);
  EXPECT_EQ(c.lost, 5u);
  EXPECT_EQ(c.missing, 5u);
  EXPECT_EQ(c.holds, 1u);
}

TEST(Pil, CorruptLateAndOutOfSequenceFramesLoseTheirTick) {
  Link link;
  tendon::ControllerInput<3, float> in;
  in.tension.setConstant(20.0f);
  for (std::uint32_t k = 0; k < 3; ++k) {
    link.feed_payload(Link::payload_of(data_of(k, in, 0.1f)));
    link.sync(k);
  }
  // Tick 3: its frame corrupted on the wire.
  Bytes f = frame_of(Link::payload_of(data_of(3, in, 0.1f)));
  f[f.size() / 2] = static_cast<std::uint8_t>(f[f.size() / 2] ^ 0x20u);
  link.feed(f);
  link.sync(3);
  EXPECT_EQ(link.last<tendon::pil::Reply>().lost, tendon::pil::Lost::corrupt);
  // Tick 4: nothing; its frame arrives during tick 5, with tick 5's: late, dropped.
  link.sync(4);
  EXPECT_EQ(link.last<tendon::pil::Reply>().lost, tendon::pil::Lost::missing);
  EXPECT_EQ(link.last<tendon::pil::Reply>().link, tendon::pil::LinkState::coast);
  link.feed_payload(Link::payload_of(data_of(4, in, 0.1f)));
  link.feed_payload(Link::payload_of(data_of(5, in, 0.1f)));
  link.sync(5);
  EXPECT_EQ(link.last<tendon::pil::Reply>().link, tendon::pil::LinkState::fresh);
  // Tick 6: only a frame numbered after it.
  link.feed_payload(Link::payload_of(data_of(9, in, 0.1f)));
  link.sync(6);
  EXPECT_EQ(link.last<tendon::pil::Reply>().lost, tendon::pil::Lost::out_of_sequence);
  const tendon::pil::End& c = link.target.counters();
  EXPECT_EQ(c.corrupt_frames, 1u);
  EXPECT_EQ(c.late_frames, 1u);
  EXPECT_EQ(c.out_of_sequence, 1u);
  EXPECT_EQ(c.lost, 3u);
  EXPECT_EQ(c.holds, 0u);  // never three in a row
}

TEST(Pil, ATicksOwnFrameIsKeptBesideAnEarlyOneAndALateOneAloneLosesTheTick) {
  Link link;
  tendon::ControllerInput<3, float> in;
  in.tension.setConstant(20.0f);
  link.feed_payload(Link::payload_of(data_of(0, in, 0.1f)));
  link.sync(0);
  // Tick 1's frame, then one numbered 2, before sync 1: tick 1 runs on its own.
  link.feed_payload(Link::payload_of(data_of(1, in, 0.1f)));
  link.feed_payload(Link::payload_of(data_of(2, in, 0.1f)));
  link.sync(1);
  EXPECT_EQ(link.last<tendon::pil::Reply>().link, tendon::pil::LinkState::fresh);
  // Tick 2's frame was consumed as early? No: it arrived before sync 1 and
  // was set aside; tick 2 finds nothing of its own now.
  link.sync(2);
  EXPECT_EQ(link.last<tendon::pil::Reply>().lost, tendon::pil::Lost::missing);
  // Only a frame of tick 2 (past) before sync 3: late, and tick 3 lost as late.
  link.feed_payload(Link::payload_of(data_of(2, in, 0.1f)));
  link.sync(3);
  EXPECT_EQ(link.last<tendon::pil::Reply>().lost, tendon::pil::Lost::late);
  EXPECT_EQ(link.target.counters().late_frames, 1u);
}

TEST(Pil, SkippedSyncsCountAsLostTicksAndHold) {
  Link link;
  tendon::ControllerInput<3, float> in;
  in.tension.setConstant(20.0f);
  link.feed_payload(Link::payload_of(data_of(0, in, 0.1f)));
  link.sync(0);
  // Ticks 1-4 never ticked; tick 5 has no frame either: the hold.
  link.sync(5);
  const auto r = link.last<tendon::pil::Reply>();
  EXPECT_EQ(r.link, tendon::pil::LinkState::held);
  const tendon::pil::End& c = link.target.counters();
  EXPECT_EQ(c.ticks, 6u);
  EXPECT_EQ(c.lost, 5u);
  EXPECT_EQ(c.holds, 1u);
  link.feed_payload(Link::payload_of(data_of(6, in, 0.1f)));
  link.sync(6);
  EXPECT_EQ(link.last<tendon::pil::Reply>().link, tendon::pil::LinkState::fresh);
}

// fingers/examples/pose-dependent.json's moment arms (the polynomials its
// R holds), under the joint-space law: the configuration and its Arms terms.
struct PoseFinger {
  tendon::pil::Config config;
  std::vector<tendon::pil::Arms> terms;
};
PoseFinger pose_finger() {
  PoseFinger out;
  tendon::pil::Config& c = out.config;
  c.n = 2;
  c.law = 0;
  c.arm_order = 3;
  const float r0[2][3] = {{0.007f, -0.006f, -0.006f}, {0.005f, 0.004f, -0.006f}};
  const float r1[2][3] = {{0.0015f, 0.0f, 0.0f}, {0.0f, -0.001f, 0.0012f}};
  const float r2[2][3] = {{0.0f, 0.0f, 0.0008f}, {0.0f, 0.0f, -0.0004f}};
  for (int t = 1; t <= 3; ++t) {
    tendon::pil::Arms a;
    a.n = 2;
    a.term = static_cast<std::uint8_t>(t);
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 3; ++i) {
        if (t == 1) c.r[j][i] = r0[j][i];
        a.c[j][i] = t == 1 ? r1[j][i] : (t == 2 ? r2[j][i] : 0.0f);
      }
      a.q_min[j] = j == 0 ? -0.1745f : -0.0873f;
      a.q_max[j] = j == 0 ? 1.658f : 1.745f;
    }
    out.terms.push_back(a);
  }
  c.f_min = 5.0f;
  c.f_max = 120.0f;
  tendon::JointSpaceController<2, float>::Config k;
  k.gains.kp << 5330.0f, 10660.0f;
  k.gains.kp_internal = 0.37f;
  k.gains.kd = 320.0f;
  k.stiffness.k << 0.6f, 0.3f;
  k.safety.u_max = 24.0f;
  k.dt = 0.001f;
  tendon::pil::pack(k, c);
  return out;
}

// Arms frames before the configuration: the target runs the controller on
// the map at the measured pose, tick for tick as the library's
// update(arms, ...) on the same polynomials, which at a flexed pose commands
// other voltages than the map at q = 0 does.
TEST(Pil, MomentArmsThatChangeWithThePoseCrossTheWireAndTheTargetFollowsThem) {
  const PoseFinger pf = pose_finger();
  Link link;
  for (const auto& a : pf.terms) link.feed_payload(Link::payload_of(a));
  const std::size_t answers = link.answers.size();
  link.feed_payload(Link::payload_of(pf.config));
  ASSERT_EQ(link.answers.size(), answers + 1);  // the terms take no answer, the configuration one
  ASSERT_EQ(link.last<tendon::pil::Ready>().status, tendon::pil::ConfigStatus::ok);

  // The library's controller on the library's PoseMap of the same numbers.
  tendon::PoseMap<2, float, 3>::Coefficients coef;
  for (auto& m : coef) m.setZero();
  Eigen::Matrix<float, 2, 1> lo, hi;
  for (int j = 0; j < 2; ++j) {
    lo(j) = pf.terms[0].q_min[j];
    hi(j) = pf.terms[0].q_max[j];
    for (int i = 0; i < 3; ++i) {
      coef[0](j, i) = pf.config.r[j][i];
      for (int t = 1; t <= 3; ++t)
        coef[static_cast<std::size_t>(t)](j, i) = pf.terms[static_cast<std::size_t>(t - 1)].c[j][i];
    }
  }
  const auto arms = tendon::PoseMap<2, float, 3>::create(coef, lo, hi);
  ASSERT_TRUE(arms);
  tendon::JointSpaceController<2, float>::Config k;
  tendon::pil::Config packed = pf.config;
  ASSERT_TRUE(tendon::pil::unpack(packed, k));
  auto reference = tendon::JointSpaceController<2, float>::create(arms->at(Eigen::Vector2f::Zero())->R(),
                                                                  {pf.config.f_min, pf.config.f_max}, k);
  auto constant = reference;
  ASSERT_TRUE(reference && constant);

  tendon::ControllerInput<2, float> in;
  tendon::ControllerReference<2, float> ref;
  ref.q_d << 0.7f, 1.0f;
  tendon::ControllerOutput<2, float> out, out_constant;
  float largest_difference = 0.0f;
  for (std::uint32_t k_tick = 0; k_tick < 50; ++k_tick) {
    const float s = static_cast<float>(k_tick) / 49.0f;
    in.joint_angle << 1.2f * s, 1.5f * s;  // towards full flexion
    for (int i = 0; i < 3; ++i) {
      in.tension(i) = 15.0f + 2.0f * static_cast<float>(i) + s;
      in.actuator_velocity(i) = 1e-3f * static_cast<float>(i);
    }
    tendon::pil::Data d;
    d.n = 2;
    d.seq = k_tick;
    for (int i = 0; i < 3; ++i) {
      d.tension[i] = in.tension(i);
      d.velocity[i] = in.actuator_velocity(i);
    }
    for (int j = 0; j < 2; ++j) {
      d.angle[j] = in.joint_angle(j);
      d.ref[j] = ref.q_d(j);
    }
    link.feed_payload(Link::payload_of(d));
    link.sync(k_tick);
    const auto r = link.last<tendon::pil::Reply>();
    EXPECT_EQ(r.link, tendon::pil::LinkState::fresh);
    const tendon::ControlStatus st = reference->update(*arms, in, ref, out);
    (void)constant->update(in, ref, out_constant);
    EXPECT_EQ(r.status, static_cast<std::uint8_t>(st)) << "tick " << k_tick;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(r.u[i], out.u(i)) << "tick " << k_tick;  // the same code on the same numbers
      largest_difference = std::max(largest_difference, std::abs(out.u(i) - out_constant.u(i)));
    }
  }
  EXPECT_GT(largest_difference, 0.1f);  // the arms matter: a target ignoring them would fail above

  // A configuration that counts terms which did not come first, or whose
  // terms came before an earlier configuration, is refused.
  link.feed_payload(Link::payload_of(pf.config));
  EXPECT_EQ(link.last<tendon::pil::Ready>().status, tendon::pil::ConfigStatus::arms_missing);
  link.feed_payload(Link::payload_of(pf.terms[0]));
  link.feed_payload(Link::payload_of(pf.terms[2]));
  link.feed_payload(Link::payload_of(pf.config));
  EXPECT_EQ(link.last<tendon::pil::Ready>().status, tendon::pil::ConfigStatus::arms_missing);
  // Terms whose arm changes sign inside the range: the map is refused there.
  PoseFinger flips = pose_finger();
  flips.terms[0].c[0][0] = -0.02f;  // the flexor's proximal arm 0.007 - 0.02 q: negative beyond 0.35 rad
  for (const auto& a : flips.terms) link.feed_payload(Link::payload_of(a));
  link.feed_payload(Link::payload_of(flips.config));
  EXPECT_EQ(link.last<tendon::pil::Ready>().status, tendon::pil::ConfigStatus::map_refused);
  // A term of another finger's size does not decode: the frame is counted corrupt.
  Bytes p = Link::payload_of(pf.terms[0]);
  p[2] = 4;  // the term byte, beyond kMaxArmOrder
  const std::uint32_t corrupt = link.target.counters().corrupt_frames;
  link.feed_payload(p);
  EXPECT_EQ(link.target.counters().corrupt_frames, corrupt + 1);
  // The constant finger after it: no terms, and none needed.
  link.feed_payload(Link::payload_of(r2_config()));
  EXPECT_EQ(link.last<tendon::pil::Ready>().status, tendon::pil::ConfigStatus::ok);
}

TEST(Pil, ARefusedConfigurationSaysWhyAndRunsNothing) {
  Link link;
  tendon::pil::Config bad = r2_config();
  for (int i = 0; i < 4; ++i) bad.r[0][i] = 0.01f;  // every tendon flexes joint 0: not tendon-controllable
  link.feed_payload(Link::payload_of(bad));
  const auto ready = link.last<tendon::pil::Ready>();
  EXPECT_EQ(ready.status, tendon::pil::ConfigStatus::map_refused);
  EXPECT_EQ(ready.n, 0);
  link.sync(0);
  const auto r = link.last<tendon::pil::Reply>();
  EXPECT_EQ(r.link, tendon::pil::LinkState::held);
  // More joints than a PIL image runs: the message cannot even carry them.
  bad = r2_config();
  bad.n = 5;
  link.feed_payload(Link::payload_of(bad));
  EXPECT_EQ(link.last<tendon::pil::Ready>().status, tendon::pil::ConfigStatus::bad_message);
  // The tendon-space law's configuration sent as the joint-space law's: its
  // values do not match the table.
  bad = r2_config();
  tendon::pil::pack(tendon::TendonSpaceController<3, float>::Config{}, bad);
  link.feed_payload(Link::payload_of(bad));
  EXPECT_EQ(link.last<tendon::pil::Ready>().status, tendon::pil::ConfigStatus::bad_message);
}

}  // namespace
