/// \file
/// Semihosting self-test image: runs the scenario of scenario.hpp on the
/// target, checks every invariant there, compares each value with the one
/// the host computed with the same library (tendon_fw_expected.hpp, generated
/// at build time), prints the comparison and instruction counts, and exits 0
/// only if everything agreed.
///
///   qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none
///     -semihosting-config enable=on,target=native -icount shift=10,sleep=off
///     -kernel fw_selftest.elf

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "icount.hpp"
#include "scenario.hpp"
#include "semihosted.hpp"
#include "tendon_fw_expected.hpp"

#ifndef TENDON_FW_SCALAR
#define TENDON_FW_SCALAR float
#endif

extern "C" const char tendon_fw_image_name[] = "fw_selftest";

namespace {

using S = TENDON_FW_SCALAR;
using E = fw::Expected<S>;
using fw::Kind;

double d(S x) { return static_cast<double>(x); }

/// Scale of each kind of value, in its unit: the largest magnitude the
/// scenario produces, rounded up.
S scale(Kind kind) {
  switch (kind) {
    case Kind::exact: return S(0);
    case Kind::status: return S(0);
    case Kind::unit: return S(1);
    case Kind::inverse: return S(300);  // |R^+| <= 1 / 0.0038 m ~ 263 1/m
    case Kind::tension: return S(200);  // f_max = 178 N
    case Kind::torque: return S(4);     // |tau| <= 3.5 N·m here
    case Kind::command: return S(32);   // |u| <= u_max = 24 V
  }
  return S(0);
}

/// Host and target run the same code, but not the same instructions: the
/// host vectorises (SSE) and so sums in another order, the target contracts
/// a*b+c into one fused multiply-add. Each operation rounds within eps/2, a
/// value here goes through a few tens of operations and a 3x3 or 2x2 solve
/// whose condition number is below 10 for the R2 map, so 64 eps of the
/// value's scale bounds the difference with a wide margin while still
/// catching any real error (one wrong term is far larger).
S tolerance(Kind kind) { return S(64) * std::numeric_limits<S>::epsilon() * scale(kind); }

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::exact: return "exact";
    case Kind::status: return "status";
    case Kind::unit: return "unit";
    case Kind::inverse: return "inverse";
    case Kind::tension: return "tension";
    case Kind::torque: return "torque";
    case Kind::command: return "command";
  }
  return "?";
}

using JointVector = tendon::TendonMap<3, S>::JointVector;
using TendonVector = tendon::TendonMap<3, S>::TendonVector;
using Loop = fw::ControlLoop<S>;
using Output = Loop::Output;
using Result = tendon::TdaResult<3, S>;
// A sanity bound on the simplex's pivots (it takes 1 to 3 here); Algorithm
// 2 is held to its own bound, TensionDistribution::kMaxUsefulIterations.
constexpr int kMaxPivots = 64;

/// One solve, called through a plain function pointer by the counter.
struct SolveCall {
  const tendon::TensionDistribution<3, S>* tda;
  const JointVector* tau;
  Result out;
  tendon::SolveStatus status;
  static void run(void* self) {
    auto* c = static_cast<SolveCall*>(self);
    c->status = c->tda->solve(*c->tau, c->out);
  }
};

/// A tick's output with the status update() returned.
struct Tick {
  Output out;
  tendon::ControlStatus status = tendon::ControlStatus::reference_fault;
};

/// Statuses a and b (SolveStatus or ControlStatus: ok = 0, scaled = 1 in
/// both) of two solutions with torque scales alpha_a and alpha_b say the
/// same: equal, or ok against scaled when both alphas are 1 to within
/// rounding (which side of alpha == 1 a computed alpha lands on depends on
/// the order of its operations).
bool same_status(int a, S alpha_a, int b, S alpha_b) {
  if (a == b) return true;
  const S tol = tolerance(Kind::unit);
  return a + b == 1 && std::fabs(alpha_a - S(1)) <= tol && std::fabs(alpha_b - S(1)) <= tol;
}

/// Calls a callable through a plain function pointer, for the counter.
template <class F>
void call_thunk(void* f) {
  (*static_cast<F*>(f))();
}

class Checker {
 public:
  explicit Checker(const fw::InstructionCounter& counter) : counter_(&counter) {}

  // ------------------------------------------------------------ comparison
  void compare(const char* name, int index, Kind kind, S value) {
    if (next_ >= E::kCount) {
      fail("%s[%d]: the host produced only %d values", name, index, E::kCount);
      return;
    }
    const int k = next_++;
    if (std::strcmp(name, E::kName[k]) != 0 || index != E::kIndex[k]) {
      fail("value %d is %s[%d] on the target but %s[%d] on the host", k, name, index, E::kName[k], E::kIndex[k]);
      return;
    }
    const S expected = E::kValue[k];
    const S diff = std::fabs(value - expected);
    const S tol = tolerance(kind);
    bool ok = (std::isnan(value) && std::isnan(expected)) ||
              (kind == Kind::exact || kind == Kind::status ? value == expected : diff <= tol);
    const char* note = ok ? "" : "  <-- MISMATCH";
    if (!ok && kind == Kind::status &&
        same_status(static_cast<int>(value), alpha_target_, static_cast<int>(expected), alpha_host_)) {
      ok = true;
      note = "  (ok vs scaled: alpha is 1 to within rounding)";
    }
    if (std::strstr(name, ".alpha") != nullptr) {
      alpha_target_ = value;
      alpha_host_ = expected;
    }
    const int ki = static_cast<int>(kind);
    if (std::isfinite(diff) && diff > worst_[ki]) worst_[ki] = diff;
    ++compared_;
    std::printf("  %-22s[%2d] %-8s target %+.9e host %+.9e diff %.2e%s\n", name, index, kind_name(kind), d(value),
                d(expected), d(diff), note);
    if (!ok) ++failures_;
  }

  // ------------------------------------------------------------ invariants
  void expect(bool condition, const char* what) {
    ++invariants_;
    if (!condition) fail("invariant: %s", what);
  }

  template <class... Args>
  void fail(const char* format, Args... args) {
    ++failures_;
    std::printf("FAIL ");
    std::printf(format, args...);
    std::printf("\n");
  }

  // ------------------------------------------------------------ scenario observer
  void map(const tendon::TendonMap<3, S>& m) {
    std::printf("map (R2 index finger, (18))\n");
    const S u = tolerance(Kind::unit);
    expect((m.R() * m.W().transpose()).cwiseAbs().maxCoeff() <= u * S(0.01), "R W^T = 0");
    expect(std::fabs(m.W().norm() - S(1)) <= u, "|W| = 1");
    expect(m.W().minCoeff() > S(0), "W > 0");
    expect((m.P() * m.P_inverse() - Eigen::Matrix<S, 4, 4>::Identity()).cwiseAbs().maxCoeff() <= u, "P P^-1 = I");
    expect((m.R() * m.pseudo_inverse() - Eigen::Matrix<S, 3, 3>::Identity()).cwiseAbs().maxCoeff() <= u, "R R^+ = I");
    expect(m.w_ratio() >= S(1), "w_ratio >= 1");
    fw::visit_map(m, [this](const char* n, int i, Kind k, S v) { compare(n, i, k, v); });
  }

  void tda(int a, int k, const tendon::TensionDistribution<3, S>& tda, const JointVector& tau, const Result& r,
           tendon::SolveStatus status) {
    const char* alg = tendon::to_string(fw::kAlgorithms[a]);
    // Instructions of this solve, on the same input.
    SolveCall call{&tda, &tau, Result{}, tendon::SolveStatus::invalid_input};
    const std::uint32_t insns = counter_->count(&SolveCall::run, &call);
    expect(call.out.f == r.f && call.out.alpha == r.alpha && call.status == status,
           "a repeated solve gives the same result");
    if (status != tendon::SolveStatus::invalid_input && insns > worst_insns_[a]) worst_insns_[a] = insns;
    std::printf("tda %s case %d: tau* = (%+.4g, %+.4g, %+.4g) N m -> %s, alpha %.6g, %d iterations, %u instructions\n",
                alg, k, d(tau(0)), d(tau(1)), d(tau(2)), tendon::to_string(status), d(r.alpha), r.iterations,
                static_cast<unsigned>(insns));
    check_tda_invariants(tda, tau, r, status);
    // The three algorithms agree (exact is solved first).
    if (a == 0) {
      exact_[k] = r;
      exact_status_[k] = status;
    } else {
      const Result& e = exact_[k];
      expect(same_status(static_cast<int>(status), r.alpha, static_cast<int>(exact_status_[k]), e.alpha),
             "the algorithms agree on the status");
      expect(std::fabs(r.alpha - e.alpha) <= tolerance(Kind::unit), "the algorithms agree on alpha");
      expect((r.f - e.f).cwiseAbs().maxCoeff() <= tolerance(Kind::tension), "the algorithms agree on f");
      expect(std::fabs(r.t - e.t) <= tolerance(Kind::tension), "the algorithms agree on t");
    }
    fw::visit_tda(fw::kAlgorithms[a], r, status,
                  [this](const char* n, int i, Kind kind, S v) { compare(n, i, kind, v); });
  }

  /// What the host tests check of every solve: Problem 1's constraints for
  /// a valid torque, the safe output for an invalid one.
  void check_tda_invariants(const tendon::TensionDistribution<3, S>& tda, const JointVector& tau, const Result& r,
                            tendon::SolveStatus status) {
    const auto lim = tda.limits();
    const auto& w = tda.w();
    const bool finite = tendon::detail::all_finite(tau);
    if (!finite) expect(status == tendon::SolveStatus::invalid_input, "a non-finite torque is invalid input");
    if (status == tendon::SolveStatus::ok || status == tendon::SolveStatus::scaled) {
      expect(finite, "only a finite torque is solved");
      expect(r.f.minCoeff() >= lim.f_min && r.f.maxCoeff() <= lim.f_max, "f_min <= f <= f_max");
      expect(r.alpha >= S(0) && r.alpha <= S(1), "0 <= alpha <= 1");
      expect((status == tendon::SolveStatus::ok) == (r.alpha == S(1)), "ok exactly when alpha = 1");
      const JointVector residual = tda.map().R() * r.f - r.alpha * tau;
      expect(residual.cwiseAbs().maxCoeff() <= tolerance(Kind::torque), "R f = alpha tau*");
      expect(std::fabs(tda.map().W().dot(r.f.transpose()) - r.t) <= tolerance(Kind::tension), "t = W f");
      expect(r.f.minCoeff() - lim.f_min <= tolerance(Kind::tension), "t least: some tendon at f_min");
      const tendon::Algorithm algorithm = tda.settings().algorithm;
      const int bound = algorithm == tendon::Algorithm::paper     ? tda.settings().max_iterations
                        : algorithm == tendon::Algorithm::simplex ? kMaxPivots
                                                                  : 1;
      expect(r.iterations >= 1 && r.iterations <= bound, "1 <= iterations <= the algorithm's bound");
    } else if (status == tendon::SolveStatus::invalid_input) {
      expect(!finite || !tendon::detail::all_finite(tda.v(tau)),
             "invalid input only for a non-finite tau* or R^+ tau*");
      expect(r.alpha == S(0) && r.iterations == 0, "invalid input: alpha = 0, no iterations");
      expect((r.f - r.t * w).cwiseAbs().maxCoeff() <= tolerance(Kind::tension), "invalid input: f = t w");
      expect(std::fabs(r.f.minCoeff() - lim.f_min) <= tolerance(Kind::tension), "invalid input: min f = f_min");
      expect(r.f.maxCoeff() <= lim.f_max, "invalid input: max f <= f_max");
    } else {
      fail("status %s: the fixed torques must all be solved", tendon::to_string(status));
    }
  }

  template <class Step>
  void tick(int k, Step& step, const Loop& loop, const Output& out, const tendon::ControlStatus& status) {
    const std::uint32_t insns = counter_->count(&call_thunk<Step>, &step);
    const bool fault = status == tendon::ControlStatus::sensor_fault;
    if (!fault && insns > worst_tick_insns_) worst_tick_insns_ = insns;
    if (fault && insns > worst_fault_insns_) worst_fault_insns_ = insns;
    std::printf(
        "tick %2d (sensor sample %d): %s, alpha %.6g, %d saturated, u = (%+.4f, %+.4f, %+.4f, %+.4f) V, "
        "%u instructions\n",
        k, k % fw::kSensorSamples, tendon::to_string(status), d(out.tda.alpha), out.saturated, d(out.u(0)), d(out.u(1)),
        d(out.u(2)), d(out.u(3)), static_cast<unsigned>(insns));
    check_tick_invariants(k, loop, out, status);
    ticks_[k] = {out, status};
    fw::visit_tick(out, status, [this](const char* n, int i, Kind kind, S v) { compare(n, i, kind, v); });
  }

  /// What the controller must guarantee on every tick, and law (30)
  /// recomputed here from the readings for every command it did not clamp.
  void check_tick_invariants(int k, const Loop& loop, const Output& out, tendon::ControlStatus status) {
    const auto& ctl = loop.controller();
    const auto& c = ctl.config();
    const auto& g = c.gains;
    const auto& map = ctl.tda().map();
    const auto lim = ctl.tda().limits();
    const auto in = fw::sensor_sample<S>(k % fw::kSensorSamples);
    // A NaN load cell is replaced by its last good reading (the controller
    // then runs the whole law on it); with more than one, or before any
    // good tick, the last command decays.
    int bad = 0;
    TendonVector used = in.tension;
    for (int i = 0; i < 4; ++i) {
      if (std::isfinite(in.tension(i))) {
        last_tension_(i) = in.tension(i);
      } else {
        used(i) = last_tension_(i);
        ++bad;
      }
    }
    expect(tendon::detail::all_finite(out.u), "u finite");
    expect(out.u.cwiseAbs().maxCoeff() <= c.safety.u_max, "|u| <= u_max");
    if (bad > 0) expect(status == tendon::ControlStatus::sensor_fault, "a NaN reading is a sensor fault");
    if (bad > 1 || (bad == 1 && !primed_)) {
      const S decay = std::exp(-c.dt / c.safety.fault_decay_time);
      expect((out.u - decay * prev_u_).cwiseAbs().maxCoeff() <= tolerance(Kind::command),
             "fault hold: the last command decays");
      prev_u_ = out.u;
      return;
    }
    if (bad == 0) {
      primed_ = true;
      expect(status == tendon::ControlStatus::ok || status == tendon::ControlStatus::scaled,
             "a good reading is served (ok or scaled)");
    }
    expect(tendon::detail::all_finite(out.f_d) && tendon::detail::all_finite(out.tau_d), "f_d, tau_d finite");
    expect(out.f_d.minCoeff() >= lim.f_min && out.f_d.maxCoeff() <= lim.f_max, "f_min <= f_d <= f_max");
    const JointVector spring = -c.stiffness.k.cwiseProduct(in.joint_angle - loop.reference().q_d);
    expect((out.tau_d - spring).cwiseAbs().maxCoeff() <= c.stiffness.integrator_limit + tolerance(Kind::torque),
           "tau_d = (22) + a bounded integral");
    // (30): u = -P^T K_p (P f - (alpha tau_d; t_d)) - k_d xdot.
    TendonVector e = map.P() * used;  // (4), on the readings the law uses
    e.head(3) -= out.tda.alpha * out.tau_d;
    e(3) -= out.tda.t;
    e.head(3) = e.head(3).cwiseProduct(g.kp);
    e(3) *= g.kp_internal;
    const TendonVector law = -(map.P().transpose() * e) - g.kd * in.actuator_velocity;
    // Beyond u_max the whole command is scaled by u_max / max |u_i|
    // (Saturation::scale, the default; no drive limit here).
    int clamped = 0;
    S peak = S(0);
    for (int i = 0; i < 4; ++i) {
      if (std::fabs(law(i)) > c.safety.u_max) ++clamped;
      peak = std::max(peak, std::fabs(law(i)));
    }
    const S scale = clamped > 0 ? c.safety.u_max / peak : S(1);
    for (int i = 0; i < 4; ++i) {
      expect(std::fabs(out.u(i)) <= c.safety.u_max, "every command within u_max");
      expect(std::fabs(out.u(i) - scale * law(i)) <= tolerance(Kind::command), "u follows (30), scaled within u_max");
    }
    expect(out.saturated == clamped, "saturated counts the clamped commands");
    prev_u_ = out.u;
  }

  /// The direct run's output of tick k.
  const Tick& tick_output(int k) const { return ticks_[k]; }

  // ------------------------------------------------------------ summary
  int finish() {
    for (int a = 0; a < 3; ++a) {
      std::printf("tda %-7s worst case over the valid torques: %5u instructions = %.2f us at 168 MHz, 1 IPC\n",
                  tendon::to_string(fw::kAlgorithms[a]), static_cast<unsigned>(worst_insns_[a]),
                  static_cast<double>(worst_insns_[a]) / 168.0);
    }
    std::printf(
        "controller tick worst case: %5u instructions = %.2f us at 168 MHz, 1 IPC"
        " (fault-hold tick: %u)\n",
        static_cast<unsigned>(worst_tick_insns_), static_cast<double>(worst_tick_insns_) / 168.0,
        static_cast<unsigned>(worst_fault_insns_));
    if (next_ != E::kCount) fail("the target produced %d values, the host %d", next_, E::kCount);
    std::printf("compared %d values with the host, checked %d invariants\n", compared_, invariants_);
    for (int k = 2; k < kKinds; ++k) {
      const Kind kind = static_cast<Kind>(k);
      std::printf("  worst |target - host| %-8s %.3e (tolerance %.3e)\n", kind_name(kind), d(worst_[k]),
                  d(tolerance(kind)));
    }
    return failures_;
  }

 private:
  static constexpr int kKinds = 7;  // the values of Kind
  const fw::InstructionCounter* counter_;
  Result exact_[fw::kTorqueCases];
  tendon::SolveStatus exact_status_[fw::kTorqueCases] = {};
  std::uint32_t worst_insns_[3] = {};
  std::uint32_t worst_tick_insns_ = 0;
  std::uint32_t worst_fault_insns_ = 0;
  TendonVector prev_u_ = TendonVector::Zero();
  TendonVector last_tension_ = TendonVector::Zero();
  bool primed_ = false;
  Tick ticks_[fw::kScenarioTicks];
  int next_ = 0;
  int compared_ = 0;
  int invariants_ = 0;
  int failures_ = 0;
  S worst_[kKinds] = {};
  S alpha_target_ = S(0);  // the last alpha compared, for a status that follows it
  S alpha_host_ = S(0);
};

// ---------------------------------------------------------------- SysTick run
// The same ticks again, this time from the SysTick interrupt as in
// fw_control, while the main thread keeps floating-point values live in
// registers: the handler's results must match the direct run, the main
// thread's must match an uninterrupted run (the exception entry stacked and
// restored the FPU context), and the painted stack shows how deep a tick went.

// SysTick period for this run [core clock cycles]: far longer than a tick
// (under -icount shift=10 a cycle is 40 ns, an instruction 1024 ns), so the
// main thread runs between ticks.
constexpr std::uint32_t kIrqPeriod = 1u << 20;
constexpr std::uint32_t kPaint = 0x5AC3E7A1u;
constexpr int kPaintWords = 1024;  // 4 KiB below main's frame

Loop irq_loop;
Tick irq_out[fw::kScenarioTicks];
volatile int irq_ticks = 0;

/// Four recurrences kept in FPU registers for n steps.
__attribute__((noinline)) void spin(S* state, int n) {
  S a = state[0], b = state[1], c = state[2], e = state[3];
  for (int i = 0; i < n; ++i) {
    a = a * S(0.99991f) + S(0.25f);
    b = b * S(1.00003f) - a * S(0.0001f);
    c = c + a * b * S(0.001f);
    e = e * S(0.9998f) + c * S(0.0002f);
  }
  state[0] = a;
  state[1] = b;
  state[2] = c;
  state[3] = e;
}

__attribute__((noinline)) std::uint32_t* stack_pointer() {
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  return sp;
}

__attribute__((noinline)) void paint(std::uint32_t* from, std::uint32_t* to) {
  for (volatile std::uint32_t* p = from; p < to; ++p) *p = kPaint;
}

void interrupt_run(Checker& checker) {
  std::printf("SysTick run: %d ticks from the interrupt, FPU registers live in the main thread\n", fw::kScenarioTicks);
  checker.expect(irq_loop.init(), "the interrupt loop initialises");
  std::uint32_t* const sp = stack_pointer();
  std::uint32_t* const bottom = sp - kPaintWords;
  paint(bottom, sp - 64);  // leave paint()'s own frame alone

  S state[4] = {S(1), S(2), S(3), S(4)};
  int rounds = 0;
  fw::board::start_systick(kIrqPeriod);
  fw::board::enable_interrupts();
  while (irq_ticks < fw::kScenarioTicks && rounds < 1000000) {
    spin(state, 64);
    ++rounds;
  }
  fw::board::disable_interrupts();
  fw::board::stop_systick();

  std::uint32_t* p = bottom;
  while (p < sp && *p == kPaint) ++p;
  const long used = (sp - p) * 4;
  std::printf(
      "  %d ticks ran while the main thread did %d rounds; stack used below main's frame: %ld bytes"
      " (spin's frame, the exception frame and the tick)\n",
      irq_ticks, rounds, used);
  checker.expect(irq_ticks == fw::kScenarioTicks, "every tick ran from SysTick");
  checker.expect(used < (kPaintWords - 64) * 4, "the tick stayed inside the painted stack");

  S again[4] = {S(1), S(2), S(3), S(4)};
  for (int r = 0; r < rounds; ++r) spin(again, 64);
  bool same = true;
  for (int i = 0; i < 4; ++i) same = same && again[i] == state[i];
  checker.expect(same, "the main thread's FPU registers survived the interrupts");

  for (int k = 0; k < fw::kScenarioTicks; ++k) {
    const Tick& a = irq_out[k];
    const Tick& b = checker.tick_output(k);
    const bool agree = a.status == b.status && a.out.saturated == b.out.saturated &&
                       (a.out.u - b.out.u).cwiseAbs().maxCoeff() <= tolerance(Kind::command) &&
                       (a.out.f_d - b.out.f_d).cwiseAbs().maxCoeff() <= tolerance(Kind::tension);
    if (!agree) checker.fail("tick %d from SysTick differs from the direct run", k);
  }
}

}  // namespace

extern "C" void SysTick_Handler() {
  const int k = irq_ticks;
  if (k < fw::kScenarioTicks) {
    irq_out[k].status = irq_loop.tick(irq_out[k].out);
    irq_ticks = k + 1;
  }
  if (k + 1 >= fw::kScenarioTicks) fw::board::stop_systick();
}

int main() {
  initialise_monitor_handles();
  std::printf("fw_selftest: tendon on %s, Scalar = %s\n",
#if defined(__ARM_ARCH_7EM__) && defined(__ARM_FP) && (__ARM_FP & 8)
              "Cortex-M7 (double-precision FPU)",
#elif defined(__ARM_ARCH_7EM__)
              "Cortex-M4F",
#else
              "unknown core",
#endif
              sizeof(S) == sizeof(float) ? "float" : "double");

  fw::InstructionCounter counter;
  counter.calibrate();
  std::printf(
      "instruction counter: %s (%u timer ticks per 10000 instructions)\n",
      counter.deterministic() ? "exact (QEMU -icount)" : "inexact, counts are meaningless (run QEMU with -icount)",
      static_cast<unsigned>(counter.ticks_per_ten_thousand()));

  Checker checker(counter);
  if (!fw::run_scenario<S>(checker)) checker.fail("the scenario was refused on the target");
  interrupt_run(checker);
  const int failures = checker.finish();
  std::printf("fw_selftest: %s (%d failures)\n", failures == 0 ? "PASS" : "FAIL", failures);
  return failures == 0 ? 0 : 1;
}
