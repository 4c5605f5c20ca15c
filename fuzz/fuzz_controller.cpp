// libFuzzer harness: controller ticks. A joint-space (30) or tendon-space
// (20)(21) controller on the R2 map, double or float, any TDA algorithm
// (the paper's with a cap of 1 to 3),
// gains of arbitrary magnitude, then a short sequence of ticks (so the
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

template <class Controller, class S>
void run(Reader& rd, const tendon::TensionDistribution<3, S>& tda) {
  tendon::ControllerGains<3, S> g;
  g.kp = std::abs(rd.scalar<S>(S(30)));
  g.kp_internal = std::abs(rd.scalar<S>(S(0.05)));
  g.kd = std::abs(rd.scalar<S>(S(300)));
  for (int j = 0; j < 3; ++j) g.stiffness(j) = std::abs(rd.scalar<S>(S(0.3)));
  g.u_max = std::abs(rd.scalar<S>(S(24)));
  g.fault_decay_time = std::abs(rd.scalar<S>(S(0.02)));
  if (rd.flag()) {
    g.ki = std::abs(rd.scalar<S>(S(1)));
    g.integrator_limit = std::abs(rd.scalar<S>(S(0.05)));
  }
  if (rd.flag()) {
    g.lock_gain = std::abs(rd.scalar<S>(S(3e4)));
    g.slack_guard_gain = std::abs(rd.scalar<S>(S(2)));
  }
  if (rd.flag()) {
    g.max_tension_reading = rd.scalar<S>(S(1000));
    g.max_velocity_reading = rd.scalar<S>(S(10));
    g.max_angle_reading = rd.scalar<S>(S(10));
  }
  tendon::ControllerConfigStatus cs = tendon::ControllerConfigStatus::ok;
  auto made = Controller::create(tda, g, &cs);
  TENDON_FUZZ_CHECK(made.has_value() == (cs == tendon::ControllerConfigStatus::ok), "create and status disagree");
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
      const int field = rd.choice(14);
      if (field < 4) in.tension(field) = rd.scalar<S>(S(50));
      else if (field < 8) in.actuator_velocity(field - 4) = rd.scalar<S>(S(0.05));
      else if (field < 11) in.joint_angle(field - 8) = rd.scalar<S>(S(1));
      else if (field == 11) ref.q_d(rd.choice(3)) = rd.scalar<S>(S(1));
      else if (field == 12) ref.tau_d(rd.choice(3)) = rd.scalar<S>(S(0.5));
      else ref.mode = rd.flag() ? tendon::ControlMode::stiffness : tendon::ControlMode::torque;
    }
    const tendon::ControlStatus st = c.update(in, ref, out);
    const char* name = tendon::to_string(st);
    TENDON_FUZZ_CHECK(st == out.status, "returned %s, stored %s", name, tendon::to_string(out.status));
    TENDON_FUZZ_CHECK(out.u.allFinite(), "non-finite command (%s)", name);
    TENDON_FUZZ_CHECK(out.u.cwiseAbs().maxCoeff() <= g.u_max, "|u| %g > u_max %g (%s)",
                      static_cast<double>(out.u.cwiseAbs().maxCoeff()), static_cast<double>(g.u_max), name);
    TENDON_FUZZ_CHECK(out.saturated >= 0 && out.saturated <= 4, "saturated %d", out.saturated);

    bool sane = true;
    for (int i = 0; i < 4; ++i)
      sane = sane && within(in.tension(i), g.max_tension_reading) &&
             within(in.actuator_velocity(i), g.max_velocity_reading);
    for (int j = 0; j < 3; ++j) sane = sane && within(in.joint_angle(j), g.max_angle_reading);
    bool ref_ok = true;
    if (ref.mode == tendon::ControlMode::stiffness) {
      for (int j = 0; j < 3; ++j) ref_ok = ref_ok && within(ref.q_d(j), g.max_angle_reading);
    } else {
      ref_ok = ref.tau_d.allFinite();
    }
    if (!sane) TENDON_FUZZ_CHECK(st == tendon::ControlStatus::sensor_fault, "bad reading gave %s", name);
    if (sane && !ref_ok) TENDON_FUZZ_CHECK(st == tendon::ControlStatus::reference_fault, "bad reference gave %s", name);
    if (st == tendon::ControlStatus::ok || st == tendon::ControlStatus::scaled ||
        st == tendon::ControlStatus::capped) {
      const auto& lim = tda.limits();
      TENDON_FUZZ_CHECK(out.f_d.allFinite() && out.f_d.minCoeff() >= lim.f_min && out.f_d.maxCoeff() <= lim.f_max,
                        "f_d outside the limits (%s)", name);
      TENDON_FUZZ_CHECK(out.tda.alpha >= S(0) && out.tda.alpha <= S(1), "alpha %g",
                        static_cast<double>(out.tda.alpha));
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
  const auto tda = tendon::TensionDistribution<3, S>::create(*tendon::presets::r2_index<S>(), {f_min, f_max}, a, cap);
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
