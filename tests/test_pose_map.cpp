// Moment arms that change with the pose (tendon::PoseMap) and the
// controller that follows them: R(q) against the polynomial summed term by
// term, the tendon's length change against a numerical integral along a path,
// the map at a pose against a TendonMap built there, the range check's
// refusal at the first pose that loses controllability, and a controller on
// the moment arms at a pose against one built there from the start.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <tendon/sim.hpp>
#include <tendon/tendon.hpp>

#include "alloc_probe.hpp"
#include "tendon/experiments/experiments.hpp"
#include "tendon/experiments/finger_file.hpp"

namespace {

using PoseMap2 = tendon::PoseMap<2, double, 3>;
using Vec2 = Eigen::Vector2d;

// A two-joint finger whose arms change with the pose, within about 30% of
// the constant ones over [-0.3, 1.5] rad.
PoseMap2::Coefficients two_joint_arms() {
  PoseMap2::Coefficients c;
  c[0] << 0.009, -0.009, 0.0, 0.0, 0.007, -0.007;
  c[1] << -0.002, 0.001, 0.0, 0.0, 0.0015, 0.0005;
  c[2] << 0.0006, 0.0, 0.0, 0.0, -0.0004, 0.0;
  c[3] << 0.0, 0.0001, 0.0, 0.0, 0.0, -0.0001;
  // The third tendon crosses both joints.
  c[0](0, 2) = 0.004;
  c[1](0, 2) = 0.0005;
  return c;
}

const Vec2 kMin(-0.3, -0.3), kMax(1.5, 1.5);

TEST(PoseMap, RIsThePolynomialOfEachJointsAngle) {
  const auto pm = PoseMap2::create(two_joint_arms(), kMin, kMax);
  ASSERT_TRUE(pm.has_value());
  const auto c = two_joint_arms();
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-0.3, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec2 q(u(rng), u(rng));
    const auto r = pm->R(q);
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) {
        double sum = 0.0;
        for (int k = 0; k <= 3; ++k) sum += c[static_cast<std::size_t>(k)](j, i) * std::pow(q(j), k);
        EXPECT_NEAR(r(j, i), sum, 1e-15) << j << "," << i;
      }
  }
}

TEST(PoseMap, LengthChangeIsTheIntegralOfTheArmsAlongAnyPath) {
  const auto pm = PoseMap2::create(two_joint_arms(), kMin, kMax);
  ASSERT_TRUE(pm.has_value());
  const Vec2 q(1.2, -0.25);
  // Two paths from 0 to q: the straight line, and joint 1 first then joint
  // 0 (two straight pieces); composite Simpson's rule over dl = R(q(s))^T dq
  // on each piece.
  auto piece = [&](const Vec2& from, const Vec2& to) {
    const int n = 2000;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int k = 0; k <= n; ++k) {
      const double s = static_cast<double>(k) / n;
      const double w = (k == 0 || k == n) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
      sum += w * (pm->R(from + s * (to - from)).transpose() * (to - from));
    }
    return Eigen::Vector3d(sum / (3.0 * n));
  };
  const Eigen::Vector3d straight = piece(Vec2::Zero(), q);
  const Eigen::Vector3d bent = piece(Vec2::Zero(), Vec2(0.0, q(1))) + piece(Vec2(0.0, q(1)), q);
  const Eigen::Vector3d closed = pm->length_change(q);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(closed(i), straight(i), 1e-12) << i;
    EXPECT_NEAR(closed(i), bent(i), 1e-12) << i;
  }
}

TEST(PoseMap, ConstantArmsAreTheConstantMap) {
  PoseMap2::Coefficients c{};
  for (auto& m : c) m.setZero();
  c[0] << 0.009, -0.009, 0.004, 0.0, 0.007, -0.007;
  const auto pm = PoseMap2::create(c, kMin, kMax);
  ASSERT_TRUE(pm.has_value());
  EXPECT_TRUE(pm->constant());
  EXPECT_FALSE(PoseMap2::create(two_joint_arms(), kMin, kMax)->constant());
  const auto fixed = tendon::TendonMap<2, double>::create(c[0]);
  ASSERT_TRUE(fixed.has_value());
  const Vec2 q(0.7, -0.2);
  const auto at = pm->at(q);
  ASSERT_TRUE(at.has_value());
  // The same map at every pose: assign()'s closed form of c[0] bit for
  // bit, create()'s factorisation to rounding.
  auto closed = *fixed;
  ASSERT_EQ(closed.assign(c[0]), tendon::MapStatus::ok);
  EXPECT_EQ(at->W(), closed.W());
  EXPECT_EQ(at->P_inverse(), closed.P_inverse());
  EXPECT_LT((at->W() - fixed->W()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((at->P_inverse() - fixed->P_inverse()).cwiseAbs().maxCoeff(),
            1e-13 * fixed->P_inverse().cwiseAbs().maxCoeff());
  EXPECT_NEAR((pm->length_change(q) - c[0].transpose() * q).norm(), 0.0, 1e-17);
  EXPECT_DOUBLE_EQ(pm->max_w_ratio(), fixed->w_ratio());
}

TEST(PoseMap, TheMapAtAPoseIsTheMapOfRThere) {
  const auto pm = PoseMap2::create(two_joint_arms(), kMin, kMax);
  ASSERT_TRUE(pm.has_value());
  const Vec2 q(0.4, 1.1);
  const auto a = pm->at(q);
  const auto b = tendon::TendonMap<2, double>::create(pm->R(q));
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->R(), b->R());
  // at() builds as the tick does (TendonMap::assign, the closed form):
  // the factorisation's map to rounding.
  EXPECT_LT((a->W() - b->W()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((a->pseudo_inverse() - b->pseudo_inverse()).cwiseAbs().maxCoeff(),
            1e-13 * b->pseudo_inverse().cwiseAbs().maxCoeff());
  auto moved = *b;
  ASSERT_EQ(moved.assign(pm->R(q)), tendon::MapStatus::ok);
  EXPECT_EQ(moved.W(), a->W());
  EXPECT_EQ(moved.P_inverse(), a->P_inverse());
  EXPECT_NEAR((a->R() * a->W().transpose()).norm(), 0.0, 1e-15);
  // (15) over the range: the largest w ratio of the grid.
  double worst = 0.0;
  constexpr int g = PoseMap2::grid_points();
  for (int x = 0; x < g; ++x)
    for (int y = 0; y < g; ++y) {
      const Vec2 p = kMin + (kMax - kMin).cwiseProduct(Vec2(x, y) / (g - 1));
      worst = std::max(worst, pm->at(p)->w_ratio());
    }
  EXPECT_DOUBLE_EQ(pm->max_w_ratio(), worst);
  EXPECT_EQ(pm->check_limits({5.0, 5.0 * worst * 1.01}), tendon::LimitsStatus::ok);
  EXPECT_EQ(pm->check_limits({5.0, 5.0 * worst * 0.99}), tendon::LimitsStatus::breaks_condition_15);
  EXPECT_EQ(pm->check_limits({5.0, 4.0}), tendon::LimitsStatus::f_min_not_below_f_max);
}

TEST(PoseMap, CreateRefusesAtTheFirstPoseThatLosesControllability) {
  // One joint: controllable while the two arms have opposite signs; the
  // first arm 0.01 - 0.02 q changes sign at q = 0.5.
  using PoseMap1 = tendon::PoseMap<1, double, 1>;
  PoseMap1::Coefficients c;
  c[0] << 0.01, -0.01;
  c[1] << -0.02, 0.0;
  const Eigen::Matrix<double, 1, 1> lo(0.0), hi(1.0), half(0.45);
  PoseMap1::Check check;
  EXPECT_FALSE(PoseMap1::create(c, lo, hi, &check).has_value());
  EXPECT_EQ(check.status, tendon::MapStatus::not_tendon_controllable);
  constexpr int g = PoseMap1::grid_points();
  EXPECT_GE(check.pose(0), 0.5 - 1e-12);  // at 0.5 itself the first arm is 0: W is not all positive
  EXPECT_LE(check.pose(0), 0.5 + 1.0 / (g - 1));
  EXPECT_TRUE(PoseMap1::create(c, lo, half, &check).has_value());
  EXPECT_EQ(check.status, tendon::MapStatus::ok);
  EXPECT_EQ(check.poses, g);
  // Bad input: a coefficient that is not finite, an empty range.
  c[1](0, 1) = std::nan("");
  EXPECT_FALSE(PoseMap1::create(c, lo, half, &check).has_value());
  EXPECT_EQ(check.status, tendon::MapStatus::not_finite);
  c[1](0, 1) = 0.0;
  EXPECT_FALSE(PoseMap1::create(c, hi, lo, &check).has_value());
  EXPECT_EQ(check.status, tendon::MapStatus::out_of_range);
}

template <class C>
typename C::Config config_for() {
  typename C::Config cfg;
  if constexpr (std::is_same_v<typename C::Gains, tendon::JointSpaceGains<2, double>>) {
    cfg.gains.kp = Vec2(9000.0, 12000.0);
    cfg.gains.kp_internal = 0.3;
  } else {
    cfg.gains.kp = 0.3;
  }
  cfg.gains.kd = 300.0;
  cfg.stiffness.k = Vec2(0.2, 0.12);
  cfg.safety.u_max = 24.0;
  cfg.floor.motor_dc_gain = 3e-3;
  cfg.floor.stall_voltage = 6e-3;
  cfg.floor.offset = 0.5;
  return cfg;
}

template <class C>
void follows_the_pose() {
  const auto pm = PoseMap2::create(two_joint_arms(), kMin, kMax);
  ASSERT_TRUE(pm.has_value());
  const tendon::TensionLimits<double> limits{5.0, 120.0};
  ASSERT_EQ(pm->check_limits(limits), tendon::LimitsStatus::ok);
  const auto cfg = config_for<C>();
  auto moving = C::create(*pm->at(Vec2::Zero()), limits, cfg);
  ASSERT_TRUE(moving.has_value());
  typename C::Input in;
  in.tension << 20.0, 30.0, 25.0;
  in.actuator_velocity << 1e-3, -2e-3, 5e-4;
  typename C::Reference ref;
  ref.q_d = Vec2(0.5, 0.9);
  // Ticks at poses along a path, each against a controller built at that pose
  // from the start: the same command, as long as both start afresh.
  for (double s : {0.1, 0.4, 0.8, 1.0}) {
    in.joint_angle = Vec2(1.4 * s, -0.2 + 1.6 * s);
    auto fresh = C::create(*pm->at(in.joint_angle), limits, cfg);
    ASSERT_TRUE(fresh.has_value());
    moving->reset();
    typename C::Output a, b;
    tendon::ControlStatus sa = tendon::ControlStatus::ok;
    TENDON_EXPECT_NO_ALLOCATION(sa = moving->update(*pm, in, ref, a));
    const tendon::ControlStatus sb = fresh->update(in, ref, b);
    EXPECT_EQ(sa, sb);
    EXPECT_LT((a.u - b.u).norm(), 1e-12 * (1.0 + b.u.norm())) << s;
    EXPECT_LT((a.f_d - b.f_d).norm(), 1e-9) << s;
    // The torque the tensions make is the one asked for, at this pose.
    EXPECT_LT((pm->R(in.joint_angle) * a.f_d - a.tda.alpha * a.tau_d).norm(), 1e-9) << s;
  }
}

TEST(PoseController, EitherLawOnTheArmsAtTheMeasuredPoseIsTheControllerBuiltThere) {
  follows_the_pose<tendon::JointSpaceController<2, double>>();
  follows_the_pose<tendon::TendonSpaceController<2, double>>();
}

// The tick's in-place rebuild (TensionDistribution::assign, the floor
// filled in place) is set_map(arms.at(q)) bit for bit, tick after tick,
// with the controllers' state carried along.
template <class C>
void rebuilds_in_place_as_set_map() {
  const auto pm = PoseMap2::create(two_joint_arms(), kMin, kMax);
  ASSERT_TRUE(pm.has_value());
  const tendon::TensionLimits<double> limits{5.0, 120.0};
  const auto cfg = config_for<C>();
  auto in_place = C::create(*pm->at(Vec2::Zero()), limits, cfg);
  auto by_map = in_place;
  ASSERT_TRUE(in_place.has_value());
  typename C::Input in;
  in.tension << 20.0, 30.0, 25.0;
  typename C::Reference ref;
  ref.q_d = Vec2(0.9, 1.2);
  for (int k = 0; k < 200; ++k) {
    const double s = k / 200.0;
    in.joint_angle = Vec2(1.4 * s, -0.2 + 1.6 * s);
    in.actuator_velocity << 1e-3 * std::sin(k), -2e-3, 5e-4 * s;
    in.tension += Eigen::Vector3d(0.1, -0.05, 0.02);
    typename C::Output a, b;
    const tendon::ControlStatus sa = in_place->update(*pm, in, ref, a);
    ASSERT_EQ(by_map->set_map(*pm->at(in.joint_angle)), tendon::LimitsStatus::ok);
    const tendon::ControlStatus sb = by_map->update(in, ref, b);
    ASSERT_EQ(sa, sb) << k;
    ASSERT_EQ(a.u, b.u) << k;
    ASSERT_EQ(a.f_d, b.f_d) << k;
    ASSERT_EQ(a.margin, b.margin) << k;
  }
}

TEST(PoseController, TheInPlaceRebuildIsSetMapBitForBit) {
  rebuilds_in_place_as_set_map<tendon::JointSpaceController<2, double>>();
  rebuilds_in_place_as_set_map<tendon::TendonSpaceController<2, double>>();
}

// TensionDistribution::assign: the distribution of the map at the new arms
// (all three solvers, bit for bit), or, where the map or (15) is refused
// there, the one it was.
TEST(PoseTda, AssignIsTheDistributionBuiltAtTheNewArmsOrKeepsTheOld) {
  using Tda = tendon::TensionDistribution<2, double>;
  const auto pm = PoseMap2::create(two_joint_arms(), kMin, kMax);
  ASSERT_TRUE(pm.has_value());
  const tendon::TensionLimits<double> limits{5.0, 120.0};
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (tendon::Algorithm alg : {tendon::Algorithm::exact, tendon::Algorithm::paper, tendon::Algorithm::simplex}) {
    tendon::TdaSettings settings;
    settings.algorithm = alg;
    auto moving = Tda::create(*pm->at(Vec2::Zero()), limits, settings);
    ASSERT_TRUE(moving.has_value());
    for (int k = 0; k < 20; ++k) {
      const Vec2 q = kMin + (kMax - kMin).cwiseProduct(Vec2(0.5 * (u(rng) + 1.0), 0.5 * (u(rng) + 1.0)));
      ASSERT_TRUE(moving->assign(pm->R(q)).ok());
      const auto fresh = Tda::create(*pm->at(q), limits, settings);
      ASSERT_TRUE(fresh.has_value());
      EXPECT_EQ(moving->map().P_inverse(), fresh->map().P_inverse());
      for (int t = 0; t < 20; ++t) {
        const Vec2 tau(0.6 * u(rng), 0.4 * u(rng));
        tendon::TdaResult<2, double> a, b;
        EXPECT_EQ(moving->solve(tau, a), fresh->solve(tau, b));
        EXPECT_EQ(a.f, b.f);
        EXPECT_EQ(a.alpha, b.alpha);
      }
    }
    // Refusals keep the distribution: a tendon that pushes (the map), and
    // limits (15) no longer allows at these arms.
    const Vec2 tau(0.3, -0.2);
    tendon::TdaResult<2, double> before, after;
    (void)moving->solve(tau, before);
    auto r = pm->R(Vec2(0.5, 0.5));
    r(0, 0) = -r(0, 0);
    r(1, 0) = 0.0;
    const tendon::SetupStatus bad_map = moving->assign(r);
    EXPECT_EQ(bad_map.map, tendon::MapStatus::not_tendon_controllable);
    auto lopsided = pm->R(Vec2(0.5, 0.5));
    lopsided.col(2) *= 40.0;  // w then leans far towards the other tendons: (15) needs f_max / f_min > 24
    const tendon::SetupStatus bad_limits = moving->assign(lopsided);
    EXPECT_EQ(bad_limits.map, tendon::MapStatus::ok);
    EXPECT_EQ(bad_limits.limits, tendon::LimitsStatus::breaks_condition_15);
    (void)moving->solve(tau, after);
    EXPECT_EQ(before.f, after.f);
    tendon::SetupStatus sink;
    TENDON_EXPECT_NO_ALLOCATION(sink = moving->assign(pm->R(Vec2(0.2, 0.3))));
    EXPECT_TRUE(sink.ok());
  }
}

TEST(PoseController, APoseWhereTheMapIsRefusedHoldsWithPoseFault) {
  using C = tendon::JointSpaceController<1, double>;
  using PoseMap1 = tendon::PoseMap<1, double, 1>;
  PoseMap1::Coefficients c;
  c[0] << 0.01, -0.01;
  c[1] << -0.02, 0.0;
  const Eigen::Matrix<double, 1, 1> lo(0.0), hi(0.45);
  const auto pm = PoseMap1::create(c, lo, hi);
  ASSERT_TRUE(pm.has_value());
  C::Config cfg;
  cfg.gains.kp << 9000.0;
  cfg.gains.kp_internal = 0.3;
  cfg.gains.kd = 300.0;
  cfg.stiffness.k << 0.2;
  cfg.safety.u_max = 24.0;
  auto ctl = C::create(*pm->at(lo), {5.0, 200.0}, cfg);
  ASSERT_TRUE(ctl.has_value());
  C::Input in;
  in.tension << 20.0, 20.0;
  C::Reference ref;
  ref.q_d << 0.3;
  C::Output out;
  in.joint_angle << 0.2;
  ASSERT_EQ(ctl->update(*pm, in, ref, out), tendon::ControlStatus::ok);
  const Eigen::Vector2d last = out.u;
  in.joint_angle << 0.6;  // beyond 0.5 both arms pull the same way
  EXPECT_EQ(ctl->update(*pm, in, ref, out), tendon::ControlStatus::pose_fault);
  const double decay = std::exp(-cfg.dt / cfg.safety.fault_decay_time);
  EXPECT_LT((out.u - decay * last).norm(), 1e-12);
  in.joint_angle << 0.3;  // back where it can pull both ways
  EXPECT_NE(ctl->update(*pm, in, ref, out), tendon::ControlStatus::pose_fault);
  // A bad angle reading is the readings' fault, not the pose's.
  in.joint_angle << std::nan("");
  EXPECT_EQ(ctl->update(*pm, in, ref, out), tendon::ControlStatus::sensor_fault);
  EXPECT_STREQ(tendon::to_string(tendon::ControlStatus::pose_fault), "pose_fault");
}

// ------------------------------------------------------------------ plant

// The two-joint plant with the arms above, every joint within its range.
tendon::sim::PlantConfig<2> pose_plant() {
  tendon::sim::PlantConfig<2> c;
  const auto arms = two_joint_arms();
  c.R = arms[0];
  for (int k = 0; k < 3; ++k) c.arm_terms[static_cast<std::size_t>(k)] = arms[static_cast<std::size_t>(k) + 1];
  c.q_min = kMin;
  c.q_max = kMax;
  c.joint_inertia = Vec2(1.2e-4, 3.0e-5);
  return c;
}

// How much each tendon's path shortens from q = 0 to q (PoseMap's closed
// form): the actuator travel that keeps the stretch of q = 0.
Eigen::Vector3d pose_map_at_rest_shortening(const Vec2& q) {
  return PoseMap2::create(two_joint_arms(), kMin, kMax)->length_change(q);
}

// The stored energy of the held, undamped plant from its state alone: the
// joints' kinetic energy and the tendons' elastic energy, the stretch from
// a numerical integral of the arms (Simpson, not the plant's closed form).
double held_energy(const tendon::sim::PlantConfig<2>& c, const tendon::sim::PlantState<2>& s, bool constant = false) {
  auto arms = two_joint_arms();
  if (constant)
    for (int p = 1; p <= 3; ++p) arms[static_cast<std::size_t>(p)].setZero();
  double e = 0.5 * (c.joint_inertia.array() * s.qdot.array().square()).sum();
  for (int i = 0; i < 3; ++i) {
    double length = 0.0;
    for (int j = 0; j < 2; ++j) {
      const int n = 200;
      for (int k = 0; k <= n; ++k) {
        const double q = s.q(j) * k / n;
        double r = 0.0;
        for (int p = 3; p >= 0; --p) r = r * q + arms[static_cast<std::size_t>(p)](j, i);
        length += (k == 0 || k == n ? 1.0 : (k % 2 ? 4.0 : 2.0)) * r * s.q(j) / (3.0 * n);
      }
    }
    const double stretch = s.x(i) - length;
    if (stretch > 0.0) e += 0.5 * c.tendon_stiffness(i) * stretch * stretch;
  }
  return e;
}

TEST(PosePlant, TheTendonsForcesAreTheGradientOfTheirEnergy) {
  // Held actuators, no damping: the finger swings on its tendons and keeps
  // its energy only if the torques R(q) f are the gradient of the stretch's
  // energy, that is if the arms the forces use and the length change agree.
  auto c = pose_plant();
  c.tendon_damping.setZero();
  c.joint_damping.setZero();
  c.limit_stiffness.setZero();
  c.limit_damping.setZero();
  tendon::sim::Plant<2> plant(c);
  tendon::sim::PlantState<2> s;
  s.x << 1.0e-3, 1.2e-3, 1.4e-3;
  s.q = Vec2(0.6, 0.4);
  s.qdot = Vec2(2.0, -3.0);
  plant.set_state(s);
  plant.set_hold(true);
  const double e0 = held_energy(c, plant.state());
  const double e0_constant = held_energy(c, plant.state(), true);
  double worst = 0.0, worst_constant = 0.0, q_span = 0.0;
  for (int k = 0; k < 200; ++k) {
    plant.step(Eigen::Vector3d::Zero(), 1e-3);
    worst = std::max(worst, std::abs(held_energy(c, plant.state()) - e0) / e0);
    worst_constant = std::max(worst_constant, std::abs(held_energy(c, plant.state(), true) - e0_constant) / e0);
    q_span = std::max(q_span, std::abs(plant.state().q(0) - 0.6));
  }
  EXPECT_LT(worst, 1e-5);  // the Runge-Kutta integrator's own drift
  // The energy of the arms at q = 0 is not what the plant keeps: the check can tell.
  EXPECT_GT(worst_constant, 1e-2);
  EXPECT_GT(q_span, 0.1) << "the finger must move through poses where the arms differ";
  // The plant's own stretch is the closed form of PoseMap::length_change.
  const auto pm = PoseMap2::create(two_joint_arms(), kMin, kMax);
  const auto& st = plant.state();
  EXPECT_NEAR((st.stretch - (st.x - pm->length_change(st.q))).norm(), 0.0, 1e-15);
  EXPECT_NEAR((st.tendon_torque - pm->R(st.q) * st.tension).norm(), 0.0, 1e-12);
}

// The fast integrator on arms that change with the pose (the linear model
// of the pose's bin, what it leaves out as an input that changes linearly
// over a segment) against the reference's Runge-Kutta sub-steps, open loop
// through the switches as PlantFast.MatchesTheReferenceThroughEverySwitch
// runs the constant arms: a joint-space pull that carries both joints
// across their range (many bins), violent voltages (the current limit),
// releases (slack), external torques and a brake. Within 1e-3 deg and 0.01 N.
TEST(PosePlant, TheFastIntegratorMatchesTheReferenceThroughEverySwitch) {
  auto c = pose_plant();
  c.sensors = {};
  auto cr = c;
  cr.integrator = tendon::sim::PlantIntegrator::reference;
  tendon::sim::Plant<2> fast(c), ref(cr);
  const Eigen::Vector3d x0(8e-4, 8e-4, 8e-4);
  fast.set_actuator_position(x0);
  ref.set_actuator_position(x0);
  const auto r0 = two_joint_arms()[0];
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  double dq = 0.0, df = 0.0;
  Vec2 q_lo = Vec2::Zero(), q_hi = Vec2::Zero();
  bool limited = false, slack = false;
  Eigen::Vector3d u = Eigen::Vector3d::Zero(), wild = Eigen::Vector3d::Zero();
  for (int n = 0; n < 4000; ++n) {
    // Towards a pose that sweeps both joints (voltages from the pose error
    // through R(0)^T, damped on the actuators' speed), with interludes.
    const double t = n * 1e-3;
    const Vec2 target(0.6 + std::sin(2.0 * M_PI * t / 1.6), 0.6 + std::sin(2.0 * M_PI * t / 1.1 + 1.0));
    u = Eigen::Vector3d::Constant(0.4) + 150.0 * r0.transpose() * (target - ref.state().q) - 50.0 * ref.state().xdot;
    if (n % 1000 >= 850 && n % 1000 < 950) {
      if (n % 50 == 0) wild = 24.0 * Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
      u = wild;
    }
    if (n % 1000 >= 700 && n % 1000 < 720) u = -Eigen::Vector3d::Constant(3.0);  // release every tendon
    if (n == 1200 || n == 2600) {
      fast.set_external_torque(Vec2(0.05 * uni(rng), 0.02 * uni(rng)));
      ref.set_external_torque(fast.state().external_torque);
    }
    if (n == 1500) {
      fast.set_hold(true);
      ref.set_hold(true);
    }
    if (n == 1550) {
      fast.set_hold(false);
      ref.set_hold(false);
    }
    fast.step(u, 1e-3);
    ref.step(u, 1e-3);
    dq = std::max(dq, (fast.state().q - ref.state().q).cwiseAbs().maxCoeff());
    df = std::max(df, (fast.state().tension - ref.state().tension).cwiseAbs().maxCoeff());
    q_lo = q_lo.cwiseMin(ref.state().q);
    q_hi = q_hi.cwiseMax(ref.state().q);
    for (bool b : ref.state().current_limited) limited = limited || b;
    slack = slack || ref.state().stretch.minCoeff() < 0.0;
  }
  EXPECT_TRUE(limited && slack) << limited << slack;
  // Through poses where the arms differ by far more than a bin's change (bins of 0.25 rad at most).
  EXPECT_GT((q_hi - q_lo).minCoeff(), 0.6) << q_lo.transpose() << " .. " << q_hi.transpose();
  EXPECT_GT(fast.state().exact_segments, 8000u);
  EXPECT_GT(fast.state().rk4_segments, 1000u);
  EXPECT_EQ(ref.state().exact_segments, 0u);
  EXPECT_LT(dq, 1e-3 * M_PI / 180.0);
  EXPECT_LT(df, 0.01);
  RecordProperty("largest_difference", std::to_string(dq * 180.0 / M_PI) + " deg, " + std::to_string(df) + " N");
  // A segment solved so allocates nothing, its bin's first transition
  // included (a new plant has none).
  tendon::sim::Plant<2> fresh(c);
  tendon::sim::PlantState<2> s;
  s.q = Vec2(1.2, 0.9);
  s.x = x0 + pose_map_at_rest_shortening(s.q);
  fresh.set_state(s);
  TENDON_EXPECT_NO_ALLOCATION(fresh.step(Eigen::Vector3d(0.3, 0.3, 0.3), 1e-3));
  EXPECT_GT(fresh.state().exact_segments, 0u);
  EXPECT_EQ(fresh.state().rk4_segments, 0u);
}

// The step of the pose-dependent example finger, the joint-space law with
// (22) at the stiffness of the file: the controller that follows the arms
// holds the target where the stiffness law puts it, one that keeps the
// arms at q = 0 misses it by the torque its stale map gets wrong.
TEST(PoseController, FollowingTheArmsHoldsTheStepWhereConstantArmsMissIt) {
  namespace tx = tendon::experiments;
  const tx::FingerSpec f = tx::load_finger(TENDON_SOURCE_DIR "/fingers/examples/pose-dependent.json");
  ASSERT_TRUE(f.pose_dependent());
  const tx::SetupT<2> s = tx::make_setup<2>(f, f.f_min, f.f_max, tx::GainRule::fastest_pole, 4.0, true);
  ASSERT_TRUE(s.arms.has_value());
  const Vec2 target = f.step_deg * (M_PI / 180.0);
  auto run = [&](bool follow) {
    tendon::sim::Plant<2> plant(s.plant);
    auto c = tendon::JointSpaceController<2, double>::create(s.tda, s.joint_config);
    tx::preload(plant, s, *c);
    tendon::JointSpaceController<2, double>::Input in;
    tendon::JointSpaceController<2, double>::Reference ref;
    tendon::JointSpaceController<2, double>::Output out;
    ref.q_d = target;
    for (int k = 0; k < 4000; ++k) {
      tendon::sim::read_sensors(plant.sensors(), in);
      const auto st = follow ? c->update(*s.arms, in, ref, out) : c->update(in, ref, out);
      EXPECT_TRUE(st == tendon::ControlStatus::ok || st == tendon::ControlStatus::scaled);
      plant.step(out.u, 1e-3);
    }
    return Vec2(plant.state().q - target);
  };
  const Vec2 followed = run(true), stale = run(false);
  EXPECT_LT(followed.cwiseAbs().maxCoeff(), 0.2 * M_PI / 180.0) << followed.transpose();
  EXPECT_GT(stale.cwiseAbs().maxCoeff(), 5.0 * followed.cwiseAbs().maxCoeff()) << stale.transpose();
}

}  // namespace
