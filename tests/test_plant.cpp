// Properties of the simulated plant, each against a reference computed here
// independently of the plant's code: statics of (11) and (12) in closed
// form, the actuators' analytic second-order step response, the energy
// balance, the quasi-static limit of a vanishing finger inertia, slack
// tendons, bit-for-bit determinism, no heap allocation in a step, and the
// fast integrator against Eigen's matrix exponential of the test's own
// linear model, fine Runge-Kutta steps of it, and the reference integrator.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>
#include <gtest/gtest.h>
#include <tendon/sim.hpp>

#include "alloc_probe.hpp"
#include "random.hpp"
#include "random_maps.hpp"

// Every member of the plant compiles, not only those a test calls.
template class tendon::sim::Plant<1>;
template class tendon::sim::Plant<3>;
template struct tendon::sim::PlantConfig<1>;
template struct tendon::sim::PlantState<1>;
template struct tendon::sim::SensorReadings<1>;
template class tendon::sim::detail::PlantDynamics<1>;
template class tendon::sim::detail::RungeKutta4<1>;
template class tendon::sim::detail::ExactSegments<1>;
template class tendon::sim::detail::SensorModel<1>;

namespace {

using tendon::sim::MotorParams;
using tendon::sim::Plant;
using tendon::sim::PlantConfig;
using Config3 = PlantConfig<3>;
using Plant3 = Plant<3>;
using V3 = Eigen::Vector3d;
using V4 = Eigen::Vector4d;

constexpr double kTwoPi = 6.283185307179586;

// The R2 default with perfect sensors, so that readings are the truth.
Config3 ideal_r2() {
  Config3 c = tendon::sim::r2_index_plant_config();
  c.sensors = tendon::sim::ideal_sensors<3>();
  return c;
}

// Stored energy from the state fields and the configuration alone.
double energy_of(const Config3& c, const Plant3::State& s) {
  double e = 0.0;
  for (int k = 0; k < 4; ++k) {
    const MotorParams& m = c.motors[static_cast<std::size_t>(k)];
    const double rho = m.screw_lead / (kTwoPi * m.gear_ratio);
    const double omega = s.xdot(k) / rho;
    e += 0.5 * m.inductance * s.current(k) * s.current(k);
    e += 0.5 * (m.rotor_inertia + m.gear_inertia) * omega * omega;
    const double stretch = s.x(k) - c.R.col(k).dot(s.q);
    if (stretch > 0.0) e += 0.5 * c.tendon_stiffness(k) * stretch * stretch;
  }
  for (int j = 0; j < 3; ++j) {
    e += 0.5 * c.joint_inertia(j) * s.qdot(j) * s.qdot(j);
    const double below = std::max(0.0, c.q_min(j) - s.q(j));
    const double above = std::max(0.0, s.q(j) - c.q_max(j));
    e += 0.5 * c.limit_stiffness(j) * (below * below + above * above);
  }
  if (c.surface.enabled) {
    const double p = std::max(0.0, c.surface.normal.dot(s.q) - c.surface.offset);
    e += 0.5 * c.surface.stiffness * p * p;
  }
  return e;
}

// Bitwise equality of doubles (so that even NaN payloads must agree).
template <class Derived>
bool same_bits(const Eigen::MatrixBase<Derived>& a, const Eigen::MatrixBase<Derived>& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    std::uint64_t x = 0;
    std::uint64_t y = 0;
    const double da = a(i);
    const double db = b(i);
    std::memcpy(&x, &da, sizeof x);
    std::memcpy(&y, &db, sizeof y);
    if (x != y) return false;
  }
  return true;
}

// ------------------------------------------------------------ static balance

// Motors held, an external torque on the finger: once the finger has
// settled, the tensions are (11) of the sensed positions and the torques
// balance as in (12). The actuator positions are built so that the
// equilibrium is known in closed form: x = R^T q* + f* / k and
// tau_e = -R f* balance at q = q* with tensions f* > 0.
void check_equilibrium(const Config3& c, const V3& q_star, const V4& f_star) {
  Plant3 plant(c);
  const V4 x = c.R.transpose() * q_star + f_star.cwiseQuotient(c.tendon_stiffness);
  const V3 tau_e = -c.R * f_star;
  plant.set_actuator_position(x);
  plant.set_hold(true);
  plant.set_external_torque(tau_e);
  const V4 u(0.3, -0.2, 0.1, 0.0);  // voltages do not move held motors
  for (int i = 0; i < 2000; ++i) plant.step(u, 1e-3);

  const auto& r = plant.sensors();
  const Eigen::Matrix4d k = c.tendon_stiffness.asDiagonal();
  const V4 stretch = r.actuator_position - c.R.transpose() * r.joint_angle;
  ASSERT_GT(stretch.minCoeff(), 0.0) << "every tendon must stay taut";
  // (11): 1e-9 N is far above rounding (1e5 N/m * 1e-15 m) and far below
  // what a missing or wrong term would leave.
  EXPECT_LT((r.tension - k * stretch).cwiseAbs().maxCoeff(), 1e-9) << r.tension.transpose();
  // (12), to what the decaying finger motion leaves after 2 s.
  EXPECT_LT((c.R * r.tension + tau_e).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((r.joint_angle - q_star).cwiseAbs().maxCoeff(), 1e-8) << r.joint_angle.transpose();
  EXPECT_LT((r.tension - f_star).cwiseAbs().maxCoeff(), 1e-6) << r.tension.transpose();
  EXPECT_EQ(plant.state().x, x) << "held actuators must not move";
  EXPECT_EQ(plant.state().contact_torque, V3::Zero()) << "no limit in play";
}

TEST(PlantStatics, HeldMotorsSatisfyTensionLaw11AndBalance12) {
  const Config3 c = ideal_r2();
  check_equilibrium(c, V3::Zero(), V4(20.0, 20.0, 20.0, 20.0).cwiseProduct(V4(0.347, 0.632, 0.490, 0.490)));
  check_equilibrium(c, V3(0.1, 0.6, 0.9), V4(30.0, 20.0, 45.0, 25.0));
  check_equilibrium(c, V3(-0.2, 1.2, 0.3), V4(120.0, 60.0, 15.0, 90.0));
}

TEST(PlantStatics, RandomMapsAndStiffnessesSatisfy11And12) {
  auto rng = tendon_test::make_rng(41);
  std::uniform_real_distribution<double> tension(5.0, 60.0), stiff(3e4, 1.2e5), angle(-0.3, 0.3);
  for (int n = 0; n < 5; ++n) {
    Config3 c = ideal_r2();
    c.R = tendon_test::random_map<3, double>(rng, 10.0).R;
    c.q_min.setConstant(-10.0);
    c.q_max.setConstant(10.0);
    for (int k = 0; k < 4; ++k) c.tendon_stiffness(k) = stiff(rng);
    // The finger modes of a random map are unknown: more damping so that
    // 2 s is enough to settle.
    c.joint_damping.setConstant(2e-2);
    const V3 q_star(angle(rng), angle(rng), angle(rng));
    const V4 f_star(tension(rng), tension(rng), tension(rng), tension(rng));
    SCOPED_TRACE(n);
    check_equilibrium(c, q_star, f_star);
  }
}

// ---------------------------------------------------------- actuator steps

// The unloaded actuator is the linear system L di/dt = V - R i - Ke w,
// J dw/dt = Kt i - b w, v = rho w: its step response from rest is
//   v(t) = G0 V [1 + (p2 e^{p1 t} - p1 e^{p2 t}) / (p1 - p2)]
//   x(t) = x0 + G0 V [t + (p2/p1 (e^{p1 t} - 1) - p1/p2 (e^{p2 t} - 1)) / (p1 - p2)]
// with p1, p2 the roots of L J s^2 + (R J + L b) s + (R b + Kt Ke) and
// G0 = rho Kt / (R b + Kt Ke).
struct Analytic {
  double g0;
  std::complex<double> p1, p2;
  explicit Analytic(const MotorParams& m) {
    const double j = m.rotor_inertia + m.gear_inertia;
    const double rho = m.screw_lead / (kTwoPi * m.gear_ratio);
    const double a = m.inductance * j;
    const double b = m.resistance * j + m.inductance * m.viscous_friction;
    const double c = m.resistance * m.viscous_friction + m.torque_constant * m.back_emf_constant;
    g0 = rho * m.torque_constant / c;
    const std::complex<double> d = std::sqrt(std::complex<double>(b * b - 4.0 * a * c));
    p1 = (-b + d) / (2.0 * a);
    p2 = (-b - d) / (2.0 * a);
  }
  double velocity(double v, double t) const {
    return g0 * v * (1.0 + ((p2 * std::exp(p1 * t) - p1 * std::exp(p2 * t)) / (p1 - p2)).real());
  }
  double travel(double v, double t) const {
    const std::complex<double> e =
        (p2 / p1 * (std::exp(p1 * t) - 1.0) - p1 / p2 * (std::exp(p2 * t) - 1.0)) / (p1 - p2);
    return g0 * v * (t + e.real());
  }
};

void check_step_response(const Config3& c, const V4& volts) {
  Plant3 plant(c);
  const V4 x0 = V4::Constant(-0.05);  // 5 cm of slack: the actuators run unloaded
  plant.set_actuator_position(x0);
  double t = 0.0;
  double worst_v = 0.0;
  double worst_x = 0.0;
  for (int n = 0; n < 400; ++n) {
    const double dt = n < 100 ? 1e-4 : 1e-3;  // fine through the transient, then 1 kHz
    plant.step(volts, dt);
    t += dt;
    for (int k = 0; k < 4; ++k) {
      const Analytic a(c.motors[static_cast<std::size_t>(k)]);
      const double scale = std::abs(a.g0 * volts(k));  // steady speed
      worst_v = std::max(worst_v, std::abs(plant.state().xdot(k) - a.velocity(volts(k), t)) / scale);
      worst_x = std::max(worst_x, std::abs(plant.state().x(k) - x0(k) - a.travel(volts(k), t)) / (scale * t));
    }
  }
  // RK4's local error at h |p_fast| = 0.33 is (h p)^5 / 120 = 3e-5 of the
  // fast mode, whose share of the response is |p_slow / (p_fast - p_slow)|,
  // about 3%: ~1e-6 of the steady speed. A 1% error in any parameter moves
  // the response by 1e-4 or more.
  EXPECT_LT(worst_v, 5e-6);
  EXPECT_LT(worst_x, 5e-6);
  std::printf("step response: worst velocity error %.2g, travel error %.2g of G0 V\n", worst_v, worst_x);
  for (int k = 0; k < 4; ++k) {
    const Analytic a(c.motors[static_cast<std::size_t>(k)]);
    // After 100 slow time constants the velocity is G(0) V.
    EXPECT_NEAR(plant.state().xdot(k), a.g0 * volts(k), 1e-9 * std::abs(a.g0 * volts(k)));
    EXPECT_NEAR(tendon::sim::dc_gain(c.motors[static_cast<std::size_t>(k)]), a.g0, 1e-12 * a.g0);
    EXPECT_EQ(plant.state().tension(k), 0.0);
  }
  EXPECT_EQ(plant.state().q, V3::Zero()) << "slack tendons must not move the finger";
}

TEST(PlantActuators, VoltageStepMatchesAnalyticSecondOrderResponse) {
  Config3 c = ideal_r2();
  // Four different actuators, without current limit, at large voltages.
  for (auto& m : c.motors) m.current_limit = std::numeric_limits<double>::infinity();
  c.motors[1].resistance *= 1.5;
  c.motors[1].torque_constant *= 0.8;
  c.motors[1].back_emf_constant *= 0.8;
  c.motors[2].rotor_inertia *= 3.0;
  c.motors[2].viscous_friction *= 2.0;
  c.motors[2].gear_ratio = 6.6;
  c.motors[3].inductance = 5e-3;  // complex poles: an underdamped actuator
  ASSERT_GT(std::abs(Analytic(c.motors[3]).p1.imag()), 100.0);
  check_step_response(c, V4(24.0, -10.0, 5.0, 12.0));
  // The R2 actuators as configured, below their current limit.
  check_step_response(ideal_r2(), V4(0.3, -0.25, 0.2, -0.3));
}

TEST(PlantActuators, CurrentLimitCapsStaticTensionAt220N) {
  Config3 c = ideal_r2();
  Plant3 plant(c);
  // Tendon 0 alone pulls yaw and proximal into their upper limits; the
  // others are slack.
  plant.set_actuator_position(V4(0.0, -0.05, -0.05, -0.05));
  for (int i = 0; i < 8000; ++i) plant.step(V4(24.0, 0.0, 0.0, 0.0), 1e-3);
  EXPECT_NEAR(tendon::sim::max_tension(c.motors[0]), 220.0, 1e-9);
  // The current-limited motor rings against the tendon (153 kg reflected
  // mass, lightly damped); after 8 s the ring is below 1 N.
  EXPECT_NEAR(plant.state().tension(0), 220.0, 1.0);
  EXPECT_TRUE(plant.state().current_limited[0]);
  EXPECT_GT(plant.state().q(1), c.q_max(1));
}

// ------------------------------------------------------------------- energy

TEST(PlantEnergy, NeverIncreasesWithZeroInput) {
  auto rng = tendon_test::make_rng(43);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Config3 c = ideal_r2();
  c.surface.enabled = true;  // the surface and every limit in play
  c.surface.offset = 0.02;
  for (int n = 0; n < 8; ++n) {
    Plant3 plant(c);
    Plant3::State s;
    for (int k = 0; k < 4; ++k) {
      s.x(k) = 5e-4 + 1e-3 * uni(rng);  // some taut, some slack
      s.xdot(k) = 0.02 * uni(rng);
      s.current(k) = 0.5 * uni(rng);
    }
    for (int j = 0; j < 3; ++j) {
      s.q(j) = 0.5 * (c.q_min(j) + c.q_max(j)) + 0.55 * (c.q_max(j) - c.q_min(j)) * uni(rng);
      s.qdot(j) = 5.0 * uni(rng);
    }
    plant.set_state(s);
    const double e0 = energy_of(c, plant.state());
    ASSERT_NEAR(plant.energy(), e0, 1e-12 * e0);
    double e = e0;
    double worst_rise = 0.0;
    const double h = plant.substep();
    for (int i = 0; i < 8000; ++i) {  // one sub-step per call: every sub-step is checked
      plant.step(V4::Zero(), h);
      const double e_next = energy_of(c, plant.state());
      worst_rise = std::max(worst_rise, (e_next - e) / e0);
      e = e_next;
    }
    SCOPED_TRACE(n);
    // Rounding only: 1e-13 of the initial energy per sub-step.
    EXPECT_LE(worst_rise, 1e-13);
    EXPECT_LT(e, 0.5 * e0) << "the dissipation must show";
  }
}

// --------------------------------------------------------- quasi-static limit

// Scales the finger's inertia by s and its damping by sqrt(s) (constant
// damping ratio): as s -> 0 the finger must follow the quasi-static balance
// (12), R K (x - R^T q) + tau_e = 0, of the actuator positions.
double quasi_static_error(double s) {
  Config3 c = ideal_r2();
  c.q_min.setConstant(-std::numeric_limits<double>::infinity());
  c.q_max.setConstant(std::numeric_limits<double>::infinity());
  c.joint_inertia *= s;
  c.joint_damping *= std::sqrt(s);
  c.tendon_damping *= std::sqrt(s);
  Plant3 plant(c);
  const V3 tau_e(0.02, -0.05, 0.03);
  const Eigen::Matrix4d k = c.tendon_stiffness.asDiagonal();
  const Eigen::Matrix3d kq = c.R * k * c.R.transpose();
  // Start at the quasi-static equilibrium of a 60 N preload.
  const V4 x0 = V4(0.347, 0.632, 0.490, 0.490) * 60.0 / 7.0e4;
  plant.set_actuator_position(x0);
  Plant3::State s0 = plant.state();
  s0.q = kq.ldlt().solve(c.R * k * x0 + tau_e);
  plant.set_state(s0);
  plant.set_external_torque(tau_e);
  double worst = 0.0;
  for (int n = 0; n < 400; ++n) {
    const double t = 1e-3 * n;
    V4 u;
    for (int i = 0; i < 4; ++i) u(i) = 0.3 * std::sin(kTwoPi * 3.0 * t + 1.3 * i);
    plant.step(u, 1e-3);
    const auto& st = plant.state();
    EXPECT_GT(st.stretch.minCoeff(), 0.0) << "the reference assumes taut tendons";
    const V3 q_qs = kq.ldlt().solve(c.R * k * st.x + tau_e);
    worst = std::max(worst, (st.q - q_qs).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(PlantQuasiStatic, SmallInertiaConvergesToBalance12) {
  const double e1 = quasi_static_error(1.0);
  const double e2 = quasi_static_error(1e-2);
  const double e3 = quasi_static_error(1e-4);
  // Each factor 100 in inertia must at least halve the largest deviation;
  // and at 1e-4 of the R2 inertia the finger is quasi-static to 1e-5 rad.
  EXPECT_LT(e2, 0.5 * e1) << e1 << " " << e2;
  EXPECT_LT(e3, 0.5 * e2) << e2 << " " << e3;
  EXPECT_LT(e3, 1e-5);
  EXPECT_GT(e1, 1e-6) << "the R2 finger itself is not exactly quasi-static";
  std::printf("quasi-static deviation [rad]: s=1 %.3g, 1e-2 %.3g, 1e-4 %.3g\n", e1, e2, e3);
}

// -------------------------------------------------------------------- slack

// Tendons 0..2 held, tendon 3 paid out until slack, an external torque that
// tendons 0..2 alone can balance with tensions f3 > 0: tendon 3 must carry
// exactly zero tension, and the finger must settle where the three taut
// tendons balance tau_e: q = R3^-T (x3 - f3 / k).
TEST(PlantSlack, SlackTendonCarriesNoTensionAndFingerFindsThreeTendonBalance) {
  const Config3 c = ideal_r2();
  const Eigen::Matrix3d r3 = c.R.leftCols<3>();
  const V3 f3(15.0, 10.0, 12.0);
  const V3 tau_e = -r3 * f3;
  const V4 w(0.347, 0.632, 0.490, 0.490);
  V4 f_init;
  f_init << f3, 0.0;
  f_init += 60.0 * w / w.norm();  // the same torques, plus internal tension
  ASSERT_LT((c.R * f_init + tau_e).norm(), 1e-3);

  Plant3 plant(c);
  const V4 x_init = f_init / 7.0e4;
  plant.set_actuator_position(x_init);
  plant.set_external_torque(tau_e);
  plant.set_hold(Plant3::HoldMask{{true, true, true, false}});
  bool went_slack = false;
  for (int n = 0; n < 800; ++n) {
    const double u3 = n < 300 ? -6.0 : 0.0;
    if (n == 300) plant.set_hold(true);
    plant.step(V4(0.0, 0.0, 0.0, u3), 1e-3);
    const auto& st = plant.state();
    EXPECT_GE(st.tension.minCoeff(), 0.0) << "never compressive";
    if (st.stretch(3) < 0.0) {
      went_slack = true;
      EXPECT_EQ(st.tension(3), 0.0);
      EXPECT_EQ(plant.sensors().tension(3), 0.0);
    }
  }
  ASSERT_TRUE(went_slack);
  const auto& st = plant.state();
  EXPECT_LT(st.stretch(3), -1e-4) << "well slack at the end";
  const V3 q_ref = r3.transpose().lu().solve(x_init.head<3>() - f3 / 7.0e4);
  EXPECT_GT(q_ref.cwiseAbs().maxCoeff(), 0.05) << "the finger must have moved";
  EXPECT_LT((st.q - q_ref).cwiseAbs().maxCoeff(), 1e-8) << st.q.transpose() << " vs " << q_ref.transpose();
  EXPECT_LT((st.tension.head<3>() - f3).cwiseAbs().maxCoeff(), 1e-4) << st.tension.transpose();
  EXPECT_TRUE((st.q.array() > c.q_min.array()).all() && (st.q.array() < c.q_max.array()).all());
}

// -------------------------------------------------------------- determinism

struct Trace {
  std::vector<Plant3::Readings> readings;
  std::vector<Plant3::State> states;
};

Trace run_trace(Plant3& plant, std::uint64_t input_salt) {
  auto rng = tendon_test::make_rng(input_salt);
  std::uniform_real_distribution<double> volts(-2.0, 2.0);
  Trace t;
  plant.set_actuator_position(V4(4e-4, 5e-4, 3e-4, 4e-4));
  for (int n = 0; n < 300; ++n) {
    const V4 u(volts(rng), volts(rng), volts(rng), volts(rng));
    if (n == 100) plant.set_external_torque(V3(0.05, 0.1, -0.02));
    plant.step(u, 1e-3);
    t.readings.push_back(plant.sensors());
    t.states.push_back(plant.state());
  }
  return t;
}

bool same(const Plant3::Readings& a, const Plant3::Readings& b) {
  return same_bits(a.tension, b.tension) && same_bits(a.actuator_position, b.actuator_position) &&
         same_bits(a.actuator_velocity, b.actuator_velocity) && same_bits(a.joint_angle, b.joint_angle) &&
         a.time == b.time;
}
bool same(const Plant3::State& a, const Plant3::State& b) {
  return same_bits(a.x, b.x) && same_bits(a.xdot, b.xdot) && same_bits(a.current, b.current) && same_bits(a.q, b.q) &&
         same_bits(a.qdot, b.qdot) && same_bits(a.tension, b.tension);
}

TEST(PlantDeterminism, SameSeedSameTraceBitForBit) {
  const Config3 c = tendon::sim::r2_index_plant_config();  // with sensor noise
  ASSERT_GT(c.sensors.tension.noise_stddev.minCoeff(), 0.0);
  Plant3 a(c);
  Plant3 b(c);
  const Trace ta = run_trace(a, 47);
  const Trace tb = run_trace(b, 47);
  a.reset();
  const Trace ta2 = run_trace(a, 47);
  Config3 c2 = c;
  c2.seed = c.seed + 1;
  Plant3 other(c2);
  const Trace to = run_trace(other, 47);
  int differing_readings = 0;
  for (std::size_t n = 0; n < ta.readings.size(); ++n) {
    ASSERT_TRUE(same(ta.readings[n], tb.readings[n])) << "step " << n;
    ASSERT_TRUE(same(ta.states[n], tb.states[n])) << "step " << n;
    ASSERT_TRUE(same(ta.readings[n], ta2.readings[n])) << "after reset, step " << n;
    ASSERT_TRUE(same(ta.states[n], ta2.states[n])) << "after reset, step " << n;
    // Another seed: other noise, the same physics.
    ASSERT_TRUE(same(ta.states[n], to.states[n])) << "step " << n;
    if (!same(ta.readings[n], to.readings[n])) ++differing_readings;
  }
  EXPECT_EQ(differing_readings, 300);
}

// --------------------------------------------------------------- allocation

TEST(PlantRealTime, OneStepIsAllocationFree) {
  Plant3 plant(tendon::sim::r2_index_plant_config());
  plant.set_actuator_position(V4(4e-4, 5e-4, 3e-4, 4e-4));
  const V4 u(0.5, -0.3, 0.2, 1e9);  // one saturated
  ASSERT_TRUE(
      plant.set_sensor_fault(tendon::sim::SensorChannel::tension, 2, {tendon::sim::SensorFaultKind::stuck, 0.0}));
  TENDON_EXPECT_NO_ALLOCATION(plant.step(u, 1e-3));
  TENDON_EXPECT_NO_ALLOCATION(plant.set_external_torque(V3(0.01, 0.02, 0.0)));
  TENDON_EXPECT_NO_ALLOCATION(plant.step(V4(std::nan(""), 0.0, 0.0, 0.0), 1e-3));
  TENDON_EXPECT_NO_ALLOCATION(plant.set_hold(true));
  TENDON_EXPECT_NO_ALLOCATION(plant.step(u, 1e-3));
  EXPECT_EQ(plant.state().steps, 3u);
  EXPECT_EQ(plant.state().nonfinite_inputs, 1u);
  EXPECT_EQ(plant.state().voltage(3), 24.0);
}

// ------------------------------------------------------- integration step

// The linearised plant (all tendons taut, every contact engaged) built
// here from the configuration; its eigenvalues times the plant's sub-step
// must lie inside RK4's stability region |1 + z + z^2/2 + z^3/6 + z^4/24| <= 1.
Eigen::MatrixXd linearised(const Config3& c) {
  const int m = 4;
  const int n = 3;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(3 * m + 2 * n, 3 * m + 2 * n);
  const int I = 0, X = m, V = 2 * m, Q = 3 * m, QD = 3 * m + n;
  Eigen::MatrixXd kl = Eigen::MatrixXd::Zero(n, n), cl = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) {
    kl(j, j) = c.limit_stiffness(j);
    cl(j, j) = c.limit_damping(j) + c.joint_damping(j);
  }
  if (c.surface.enabled) {
    kl += c.surface.stiffness * c.surface.normal * c.surface.normal.transpose();
    cl += c.surface.damping * c.surface.normal * c.surface.normal.transpose();
  }
  for (int k = 0; k < m; ++k) {
    const MotorParams& p = c.motors[static_cast<std::size_t>(k)];
    const double rho = p.screw_lead / (kTwoPi * p.gear_ratio);
    const double j = p.rotor_inertia + p.gear_inertia;
    const double kt = c.tendon_stiffness(k), ct = c.tendon_damping(k);
    a(I + k, I + k) = -p.resistance / p.inductance;
    a(I + k, V + k) = -p.back_emf_constant / (rho * p.inductance);
    a(X + k, V + k) = 1.0;
    a(V + k, I + k) = rho * p.torque_constant / j;
    a(V + k, V + k) = -p.viscous_friction / j - rho * rho * ct / j;
    a(V + k, X + k) = -rho * rho * kt / j;
    for (int jj = 0; jj < n; ++jj) {
      a(V + k, Q + jj) = rho * rho * kt * c.R(jj, k) / j;
      a(V + k, QD + jj) = rho * rho * ct * c.R(jj, k) / j;
      // finger row jj: R f with f = kt (x - R^T q) + ct (v - R^T qd)
      a(QD + jj, X + k) += c.R(jj, k) * kt / c.joint_inertia(jj);
      a(QD + jj, V + k) += c.R(jj, k) * ct / c.joint_inertia(jj);
      for (int ii = 0; ii < n; ++ii) {
        a(QD + jj, Q + ii) -= c.R(jj, k) * kt * c.R(ii, k) / c.joint_inertia(jj);
        a(QD + jj, QD + ii) -= c.R(jj, k) * ct * c.R(ii, k) / c.joint_inertia(jj);
      }
    }
  }
  for (int jj = 0; jj < n; ++jj) {
    a(Q + jj, QD + jj) = 1.0;
    for (int ii = 0; ii < n; ++ii) {
      a(QD + jj, Q + ii) -= kl(jj, ii) / c.joint_inertia(jj);
      a(QD + jj, QD + ii) -= cl(jj, ii) / c.joint_inertia(jj);
    }
  }
  return a;
}

void check_substep(const Config3& c) {
  const Plant3 plant(c);
  const double h = plant.substep();
  Eigen::EigenSolver<Eigen::MatrixXd> es(linearised(c), false);
  double fastest = 0.0;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    const std::complex<double> z = h * es.eigenvalues()(i);
    const std::complex<double> r = 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
    EXPECT_LE(std::abs(r), 1.0) << "eigenvalue " << es.eigenvalues()(i);
    fastest = std::max(fastest, std::abs(es.eigenvalues()(i)));
  }
  // The bound is safe but not wasteful: h |lambda|max in [0.3, 1].
  if (h < c.max_substep) {
    EXPECT_LE(h * fastest, 1.0);
    EXPECT_GE(h * fastest, 0.3);
  }
}

TEST(PlantIntegration, SubstepLiesInsideRk4StabilityRegion) {
  Config3 c = ideal_r2();
  c.surface.enabled = true;
  check_substep(c);  // the default: max_substep decides
  c.max_substep = 1.0;
  check_substep(c);  // the stability bound decides
  c.joint_inertia *= 1e-3;
  check_substep(c);  // a stiff finger
  c.surface.stiffness = 1e6;
  check_substep(c);
}

// ------------------------------------------------------ the fast integrator

using tendon::sim::PlantIntegrator;

// Every state field of the plant, in the order of linearised().
Eigen::VectorXd state_vector(const Plant3::State& s) {
  Eigen::VectorXd y(18);
  y << s.current, s.x, s.xdot, s.q, s.qdot;
  return y;
}

// The names the library gives its integrators are its enumerators' (the
// program maps its own option spellings onto them).
TEST(PlantIntegratorName, IsTheEnumeratorsSpelling) {
  EXPECT_STREQ(tendon::sim::to_string(PlantIntegrator::fast), "fast");
  EXPECT_STREQ(tendon::sim::to_string(PlantIntegrator::reference), "reference");
}

// One 1 ms tick from a taut, moving state with moderate voltages is the
// exact solution of the linear equations, against two references built
// here from the test's own linear model (A from linearised() with no limit
// or surface engaged, B the voltages into the windings and the external
// torques into the joints): exp([A B; 0 0] h) by Eigen's matrix
// exponential, and, free of any exponential, 2,000 Runge-Kutta steps of
// 0.5 us on z' = [A B; 0 0] z.
TEST(PlantFast, OneTickIsTheExactSolutionOfTheLinearEquations) {
  Config3 c = ideal_r2();
  Config3 free = c;
  free.limit_stiffness.setZero();
  free.limit_damping.setZero();
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(25, 25);
  aug.topLeftCorner(18, 18) = linearised(free);
  for (int k = 0; k < 4; ++k) aug(k, 18 + k) = 1.0 / c.motors[static_cast<std::size_t>(k)].inductance;
  for (int j = 0; j < 3; ++j) aug(15 + j, 22 + j) = 1.0 / c.joint_inertia(j);
  const double h = 1e-3;
  const Eigen::MatrixXd e = (aug * h).exp();

  Plant3 plant(c);
  Plant3::State s;
  s.x = V4(6e-4, 4e-4, 5e-4, 5.5e-4);  // 28 to 42 N
  s.xdot = V4(2e-3, -1e-3, 5e-4, -1.5e-3);
  s.current = V4(0.1, -0.05, 0.08, 0.02);
  s.q = V3(0.02, 0.3, 0.4);
  s.qdot = V3(0.1, -0.2, 0.3);
  s.x += c.R.transpose() * s.q;  // the same stretch at this posture
  plant.set_state(s);
  const V3 tau_e(0.01, -0.02, 0.005);
  plant.set_external_torque(tau_e);
  const V4 u(0.4, -0.3, 0.5, -0.2);
  Eigen::VectorXd z(25);
  z << state_vector(plant.state()), u, tau_e;
  plant.step(u, h);
  ASSERT_EQ(plant.state().exact_segments, 2u) << "two 500 us segments, both linear";
  ASSERT_EQ(plant.state().rk4_segments, 0u);
  const Eigen::VectorXd want = (e * z).head(18);
  Eigen::VectorXd w = z;
  const double dt = h / 2000.0;
  for (int n = 0; n < 2000; ++n) {
    const Eigen::VectorXd k1 = aug * w;
    const Eigen::VectorXd k2 = aug * (w + 0.5 * dt * k1);
    const Eigen::VectorXd k3 = aug * (w + 0.5 * dt * k2);
    const Eigen::VectorXd k4 = aug * (w + dt * k3);
    w += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  const Eigen::VectorXd want_rk4 = w.head(18);
  const Eigen::VectorXd got = state_vector(plant.state());
  // Per block, relative to the block's size (the state's units span nine
  // orders of magnitude). Eigen's exponential of the test's matrix as it
  // stands is accurate in norm, not entry by entry: it is 2.3e-10 off in the
  // joint velocities here, hence 1e-9. The Runge-Kutta steps (h |lambda| =
  // 0.0065 at the electrical pole) are good to about 1e-13 (checked against
  // a long double Taylor series), hence 1e-11, which the plant meets (3e-13)
  // because it balances its matrix before the exponential. Either is far
  // below what any wrong coefficient leaves.
  for (int b = 0; b < 5; ++b) {
    const int at = b < 3 ? 4 * b : 12 + 3 * (b - 3);
    const int n = b < 3 ? 4 : 3;
    const double scale = want.segment(at, n).cwiseAbs().maxCoeff();
    EXPECT_LT((got - want).segment(at, n).cwiseAbs().maxCoeff(), 1e-9 * scale) << "block " << b;
    EXPECT_LT((got - want_rk4).segment(at, n).cwiseAbs().maxCoeff(), 1e-11 * scale) << "block " << b;
  }
}

// Two plants, fast and reference, under the same voltages, torques and
// brakes: random piecewise-constant voltages up to the rated 24 V (current
// limit), releases that let tendons go slack, the surface and the joint
// limits, a brake, torque impacts. Both must agree to within the
// tolerances the closed-loop test asks for, and every kind of switch must
// have happened (so that the fallback was exercised, not only the exact
// path).
TEST(PlantFast, MatchesTheReferenceThroughEverySwitch) {
  Config3 c = ideal_r2();
  c.surface.enabled = true;
  c.surface.offset = 0.02;  // clear of the straight finger, not of a flexed one
  Config3 cr = c;
  cr.integrator = PlantIntegrator::reference;
  Plant3 fast(c), ref(cr);
  const V4 x0(6e-4, 5e-4, 6e-4, 5e-4);
  fast.set_actuator_position(x0);
  ref.set_actuator_position(x0);
  auto rng = tendon_test::make_rng(91);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  double dq = 0.0, df = 0.0;
  bool limited = false, slack = false, contact = false;
  V4 u = V4::Zero();
  for (int n = 0; n < 3000; ++n) {
    if (n % 50 == 0) {
      // Quiet (every motor pulling, about 50 N at stall), then violent.
      for (int k = 0; k < 4; ++k) u(k) = n % 400 < 200 ? 0.3 + 0.05 * uni(rng) : 24.0 * uni(rng);
      if (n % 600 == 300) u = -V4::Constant(3.0);  // release every tendon
    }
    if (n == 1000 || n == 2000) {
      fast.set_external_torque(V3(0.0, 0.3 * uni(rng), 0.2));
      ref.set_external_torque(fast.state().external_torque);
    }
    if (n == 1500) {
      fast.set_hold(true);
      ref.set_hold(true);
    }
    if (n == 1600) {
      fast.set_hold(false);
      ref.set_hold(false);
    }
    fast.step(u, 1e-3);
    ref.step(u, 1e-3);
    dq = std::max(dq, (fast.state().q - ref.state().q).cwiseAbs().maxCoeff());
    df = std::max(df, (fast.state().tension - ref.state().tension).cwiseAbs().maxCoeff());
    for (bool b : ref.state().current_limited) limited = limited || b;
    slack = slack || ref.state().stretch.minCoeff() < 0.0;
    contact = contact || ref.state().contact_torque.cwiseAbs().maxCoeff() > 0.0;
  }
  EXPECT_TRUE(limited && slack && contact) << limited << slack << contact;
  EXPECT_GT(fast.state().exact_segments, 300u);
  EXPECT_GT(fast.state().rk4_segments, 100u);
  EXPECT_LT(dq, 1e-3 * M_PI / 180.0);
  EXPECT_LT(df, 0.01);
}

// Intervals that are not a multiple of the segment: the fast plant splits
// them (segments, halvings, a Runge-Kutta remainder) and ends in the state
// the reference ends in.
TEST(PlantFast, AnyIntervalEndsWhereTheReferenceDoes) {
  Config3 c = ideal_r2();
  Config3 cr = c;
  cr.integrator = PlantIntegrator::reference;
  for (double dt : {1.37e-3, 3.0e-4, 7.0e-6, 2.0e-2, 0.1}) {
    Plant3 fast(c), ref(cr);
    const V4 x0(6e-4, 5e-4, 6e-4, 5e-4);
    fast.set_actuator_position(x0);
    ref.set_actuator_position(x0);
    const V4 u(0.3, -0.2, 0.25, -0.1);
    for (int n = 0; n < 20; ++n) {
      fast.step(u, dt);
      ref.step(u, dt);
    }
    SCOPED_TRACE(dt);
    EXPECT_LT((fast.state().q - ref.state().q).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((fast.state().tension - ref.state().tension).cwiseAbs().maxCoeff(), 1e-5);
    if (dt > 15.625e-6) {
      EXPECT_GT(fast.state().exact_segments, 0u);
    } else {
      EXPECT_EQ(fast.state().exact_segments, 0u) << "shorter than the shortest segment: Runge-Kutta";
    }
  }
}

// ----------------------------------------------------------- sheath friction

// The capstan of PlantConfig::sheath_friction, from a state set by hand:
// the actuator's side reads the tendon's tension times e^(mu theta) while
// reeling in faster than the stick band, e^(-mu theta) while paying out,
// the exponent linear in the speed within the band; the finger gets the
// tendon's tension, (11), whatever the friction.
TEST(PlantFriction, TheActuatorSideIsTheCapstanOfTheTendonsTension) {
  Config3 c = ideal_r2();
  c.sheath_friction << 0.3, 0.2, 0.1, 0.0;
  Plant3 plant(c);
  Plant3::State s;
  s.x = V4(6e-4, 5e-4, 6e-4, 5e-4);
  const double v = c.stick_velocity;
  for (double speed : {3.0 * v, -2.0 * v, 0.5 * v, -0.25 * v}) {
    s.xdot = V4::Constant(speed);
    plant.set_state(s);
    const auto& st = plant.state();
    for (int k = 0; k < 4; ++k) {
      const double stretch = s.x(k);  // q = 0
      const double f_tendon = c.tendon_stiffness(k) * stretch + c.tendon_damping(k) * speed;
      const double sigma = std::max(-1.0, std::min(1.0, speed / v));
      SCOPED_TRACE(speed);
      EXPECT_NEAR(st.finger_tension(k), f_tendon, 1e-12 * f_tendon) << k;
      EXPECT_NEAR(st.tension(k), f_tendon * std::exp(c.sheath_friction(k) * sigma), 1e-12 * f_tendon) << k;
    }
    EXPECT_NEAR(st.tendon_torque.norm(), (c.R * st.finger_tension).norm(), 1e-12);
  }
}

// Friction only takes energy: with u = 0 the stored energy never rises.
// (It need not fall faster than without: sticking, the sheath holds the
// actuators, and the tendons keep the energy the back-EMF would have
// taken.)
TEST(PlantFriction, TakesEnergyAndNeverGivesIt) {
  Config3 c = ideal_r2();
  Config3 cf = c;
  cf.sheath_friction.setConstant(0.3);
  Plant3 with(cf), without(c);
  Plant3::State s;
  s.x = V4(9e-4, 2e-4, 8e-4, 3e-4);  // unbalanced: the finger swings
  s.xdot = V4(0.01, -0.01, 0.005, -0.005);
  with.set_state(s);
  without.set_state(s);
  double e = with.energy(), worst = 0.0;
  const double e0 = e;
  for (int i = 0; i < 500; ++i) {
    with.step(V4::Zero(), 1e-3);
    without.step(V4::Zero(), 1e-3);
    worst = std::max(worst, (with.energy() - e) / e0);
    e = with.energy();
  }
  EXPECT_LE(worst, 1e-12);
  EXPECT_LT(with.energy(), 0.9 * e0) << "the dissipation must show";
  EXPECT_NE(with.energy(), without.energy()) << "the friction must act";
  EXPECT_EQ(with.state().exact_segments, 0u) << "friction runs on Runge-Kutta sub-steps";
}

TEST(PlantFast, AFastSegmentIsAllocationFree) {
  Plant3 plant(ideal_r2());
  plant.set_actuator_position(V4(6e-4, 5e-4, 6e-4, 5e-4));
  TENDON_EXPECT_NO_ALLOCATION(plant.step(V4(0.2, -0.1, 0.1, 0.0), 1e-3));
  TENDON_EXPECT_NO_ALLOCATION(plant.step(V4(0.2, -0.1, 0.1, 0.0), 1.37e-3));
  EXPECT_GE(plant.state().exact_segments, 4u);
}

}  // namespace
