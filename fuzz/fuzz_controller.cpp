// libFuzzer harness: controller ticks. A joint-space (30) or tendon-space
// (20)(21) controller on the R2 map, double or float, any TDA algorithm
// (the paper's with a cap of 1 to 3),
// gains of arbitrary magnitude (and of either sign for the loop gains, which
// create() must then refuse by name), then a short sequence of ticks (so the
// fault hold's state is exercised) with arbitrary readings and references.
//
// Invariants, every tick:
// - the command is finite and within [-u_max, u_max]; `saturated` counts
//   at most N+1 commands;
// - a reading that is not finite or beyond its limit gives sensor_fault;
//   sane readings with a bad reference give reference_fault;
// - when the status is ok, scaled or capped, the desired tensions are
//   within [f_min, f_max] and the TDA's alpha is in [0, 1] (ok: alpha = 1).
#include <cmath>
#include <cstdint>

#include <tendon/tendon.hpp>

#include "fuzz_support.hpp"

namespace {

using tendon_fuzz::Reader;

template <class S>
bool within(S v, S limit) {
  return std::abs(v) <= limit;
}

// The law's gains. The leading bytes are read alike for both laws (the
// tendon-space law discards the k_pi slot), so that a seed input lands on
// the same fields whichever law it drives; abs() keeps most gains positive,
// and zero (which create() must refuse) is among the values drawn.
template <class S>
void read_gains(Reader& rd, tendon::JointSpaceGains<3, S>& g) {
  g.kp.setConstant(std::abs(rd.scalar<S>(S(30))));
  g.kp_internal = std::abs(rd.scalar<S>(S(0.05)));
  g.kd = std::abs(rd.scalar<S>(S(300)));
}
template <class S>
void read_gains(Reader& rd, tendon::TendonSpaceGains<S>& g) {
  g.kp = std::abs(rd.scalar<S>(S(30)));
  static_cast<void>(rd.scalar<S>(S(0.05)));
  g.kd = std::abs(rd.scalar<S>(S(300)));
}
// Read after the shared blocks: per-joint torque gains of either sign
// (joint space), a tension gain of either sign (tendon space).
template <class S>
void read_signed_gains(Reader& rd, tendon::JointSpaceGains<3, S>& g) {
  if (rd.flag()) {
    g.kp(1) = rd.scalar<S>(S(30));
    g.kp(2) = rd.scalar<S>(S(30));
  }
}
template <class S>
void read_signed_gains(Reader& rd, tendon::TendonSpaceGains<S>& g) {
  if (rd.flag()) g.kp = rd.scalar<S>(S(30));
}

// The status create() must give for the law's gains, or ok if they pass
// (the shared blocks are checked after them).
template <class S>
tendon::ControllerConfigStatus law_status(const tendon::JointSpaceGains<3, S>& g) {
  if (!g.kp.allFinite() || !std::isfinite(g.kp_internal)) return tendon::ControllerConfigStatus::not_finite;
  if (!(g.kp.minCoeff() > S(0))) return tendon::ControllerConfigStatus::kp_not_positive;
  if (!(g.kp_internal > S(0))) return tendon::ControllerConfigStatus::kp_internal_not_positive;
  return tendon::ControllerConfigStatus::ok;
}
template <class S>
tendon::ControllerConfigStatus law_status(const tendon::TendonSpaceGains<S>& g) {
  if (!std::isfinite(g.kp)) return tendon::ControllerConfigStatus::not_finite;
  if (!(g.kp > S(0))) return tendon::ControllerConfigStatus::kp_not_positive;
  return tendon::ControllerConfigStatus::ok;
}

template <class Controller, class S>
void run(Reader& rd, const tendon::TensionDistribution<3, S>& tda) {
  typename Controller::Config config;
  auto& stiff = config.stiffness;
  auto& safety = config.safety;
  read_gains(rd, config.gains);
  for (int j = 0; j < 3; ++j) stiff.k(j) = std::abs(rd.scalar<S>(S(0.3)));
  safety.u_max = std::abs(rd.scalar<S>(S(24)));
  safety.fault_decay_time = std::abs(rd.scalar<S>(S(0.02)));
  if (rd.flag()) {
    stiff.ki = std::abs(rd.scalar<S>(S(1)));
    stiff.integrator_limit = std::abs(rd.scalar<S>(S(0.05)));
    if (rd.flag())
      for (int j = 0; j < 3; ++j) stiff.response_pole(j) = std::abs(rd.scalar<S>(S(3)));
  }
  if (rd.flag()) {
    safety.lock_gain = std::abs(rd.scalar<S>(S(3e4)));
    safety.slack_guard_gain = std::abs(rd.scalar<S>(S(2)));
  }
  if (rd.flag()) {
    safety.max_tension_reading = rd.scalar<S>(S(1000));
    safety.max_velocity_reading = rd.scalar<S>(S(10));
    safety.max_angle_reading = rd.scalar<S>(S(10));
  }
  read_signed_gains(rd, config.gains);
  if (rd.flag()) {  // the tension floor (FloorSettings); any offset, refused when (15) does not allow it
    config.floor.motor_dc_gain = std::abs(rd.scalar<S>(S(3e-3)));
    config.floor.stall_voltage = std::abs(rd.scalar<S>(S(6e-3)));
    config.floor.offset = std::abs(rd.scalar<S>(S(0.6)));
  }
  tendon::ControllerConfigStatus cs = tendon::ControllerConfigStatus::ok;
  auto made = Controller::create(tda, config, cs);
  TENDON_FUZZ_CHECK(made.has_value() == (cs == tendon::ControllerConfigStatus::ok), "create and status disagree");
  const tendon::ControllerConfigStatus want = law_status(config.gains);
  if (want != tendon::ControllerConfigStatus::ok)
    TENDON_FUZZ_CHECK(cs == want, "law gains should give %s, create gave %s", tendon::to_string(want),
                      tendon::to_string(cs));
  if (!made) return;
  Controller c = *made;

  typename Controller::Input in;
  typename Controller::Reference ref;
  typename Controller::Output out;
  const int ticks = 1 + rd.choice(8);
  for (int k = 0; k < ticks; ++k) {
    // Each tick changes a few fields and keeps the rest, so that sane and
    // faulty ticks follow each other.
    const int changes = rd.choice(6);
    for (int c2 = 0; c2 < changes; ++c2) {
      const int field = rd.choice(15);
      if (field < 4)
        in.tension(field) = rd.scalar<S>(S(50));
      else if (field < 8)
        in.actuator_velocity(field - 4) = rd.scalar<S>(S(0.05));
      else if (field < 11)
        in.joint_angle(field - 8) = rd.scalar<S>(S(1));
      else if (field == 11)
        ref.q_d(rd.choice(3)) = rd.scalar<S>(S(1));
      else if (field == 12)
        ref.tau_d(rd.choice(3)) = rd.scalar<S>(S(0.5));
      else if (field == 13)
        ref.mode = rd.flag() ? tendon::ControlMode::stiffness : tendon::ControlMode::torque;
      else
        in.interval = rd.scalar<S>(S(1e-3));  // the measured period, any value
    }
    const tendon::ControlStatus st = c.update(in, ref, out);
    const char* name = tendon::to_string(st);
    TENDON_FUZZ_CHECK(out.u.allFinite(), "non-finite command (%s)", name);
    TENDON_FUZZ_CHECK(out.u.cwiseAbs().maxCoeff() <= safety.u_max, "|u| %g > u_max %g (%s)",
                      static_cast<double>(out.u.cwiseAbs().maxCoeff()), static_cast<double>(safety.u_max), name);
    TENDON_FUZZ_CHECK(out.saturated >= 0 && out.saturated <= 4, "saturated %d", out.saturated);

    bool sane = true;
    for (int i = 0; i < 4; ++i)
      sane = sane && within(in.tension(i), safety.max_tension_reading) &&
             within(in.actuator_velocity(i), safety.max_velocity_reading);
    for (int j = 0; j < 3; ++j) sane = sane && within(in.joint_angle(j), safety.max_angle_reading);
    bool ref_ok = true;
    if (ref.mode == tendon::ControlMode::stiffness) {
      for (int j = 0; j < 3; ++j) ref_ok = ref_ok && within(ref.q_d(j), safety.max_angle_reading);
    } else {
      ref_ok = ref.tau_d.allFinite();
    }
    if (!sane) TENDON_FUZZ_CHECK(st == tendon::ControlStatus::sensor_fault, "bad reading gave %s", name);
    if (sane && !ref_ok) TENDON_FUZZ_CHECK(st == tendon::ControlStatus::reference_fault, "bad reference gave %s", name);
    if (st == tendon::ControlStatus::ok || st == tendon::ControlStatus::scaled || st == tendon::ControlStatus::capped) {
      const auto& lim = tda.limits();
      TENDON_FUZZ_CHECK(out.f_d.allFinite() && out.f_d.minCoeff() >= lim.f_min && out.f_d.maxCoeff() <= lim.f_max,
                        "f_d outside the limits (%s)", name);
      TENDON_FUZZ_CHECK(out.tda.alpha >= S(0) && out.tda.alpha <= S(1), "alpha %g", static_cast<double>(out.tda.alpha));
      // The floor's margin is along w only: f_d - tda.f = margin w.
      TENDON_FUZZ_CHECK(std::isfinite(out.margin) && out.margin >= S(0), "margin %g", static_cast<double>(out.margin));
      if (st != tendon::ControlStatus::capped) {
        const auto moved = (out.f_d - out.tda.f - out.margin * tda.map().w()).cwiseAbs().maxCoeff();
        TENDON_FUZZ_CHECK(moved <= S(1e-4) * (S(1) + out.f_d.cwiseAbs().maxCoeff()), "f_d off w by %g",
                          static_cast<double>(moved));
      }
    }
    if (st == tendon::ControlStatus::ok || st == tendon::ControlStatus::scaled) {
      TENDON_FUZZ_CHECK((st == tendon::ControlStatus::ok) == (out.tda.alpha == S(1)), "%s with alpha %g", name,
                        static_cast<double>(out.tda.alpha));
    }
  }
}

template <class S>
void check_controller(Reader& rd) {
  const tendon::Algorithm algorithms[] = {tendon::Algorithm::exact, tendon::Algorithm::paper,
                                          tendon::Algorithm::simplex};
  const tendon::Algorithm a = algorithms[rd.choice(3)];
  const S f_min = S(1) + S(rd.choice(20));
  const S f_max = f_min * S(2) + S(rd.byte());
  const int cap = 1 + rd.choice(3);  // the paper algorithm's cap: 1 and 2 make capped ticks common
  const auto tda = tendon::TensionDistribution<3, S>::create(*tendon::presets::r2_index<S>(), {f_min, f_max},
                                                             tendon::TdaSettings{a, cap});
  TENDON_FUZZ_CHECK(tda.has_value(), "limits [%g, %g] refused", static_cast<double>(f_min), static_cast<double>(f_max));
  if (rd.flag())
    run<tendon::JointSpaceController<3, S>>(rd, *tda);
  else
    run<tendon::TendonSpaceController<3, S>>(rd, *tda);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader rd(data, size);
  if (rd.flag())
    check_controller<double>(rd);
  else
    check_controller<float>(rd);
  return 0;
}
