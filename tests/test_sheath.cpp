// The controller's sheath correction (tendon::SheathSettings): in stiffness
// mode it reads each tension as the finger's side of its sheath, f_i
// e^(-mu_i s_i), s_i the direction tendon i must move to take out q_d - q.
// Checked against a controller without it fed the readings this file
// corrects on its own, in both laws and both scalar types; in torque mode
// and without friction it changes nothing; a tick allocates nothing. On the
// simulated finger the sheath holds a joint that is not corrected for it.
#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <tendon/presets.hpp>
#include <tendon/tendon.hpp>

#include "alloc_probe.hpp"
#include "valid_config.hpp"

namespace {

using tendon_test::valid_config;

template <class C>
C make(const typename C::Config& c) {
  using S = typename C::Scalar;
  auto ctl = C::create(tendon::presets::r2_index_radii<S>(), tendon::TensionLimits<S>{S(8.9), S(178)}, c);
  EXPECT_TRUE(ctl.has_value());
  return *ctl;
}

// The readings corrected by hand: tendon i's travel toward q_d, sum_j R_ji
// (q_d - q)_j, over the band times sum_j |R_ji|, clamped to [-1, 1]; the
// sign of its actuator's velocity where that is beyond slide_velocity.
template <class C>
typename C::Input corrected(const typename C::Map::RMatrix& R, const typename C::Config& c, typename C::Input in,
                            const typename C::Reference& ref) {
  for (int i = 0; i <= C::kJoints; ++i) {
    double travel = 0, width = 0;
    for (int j = 0; j < C::kJoints; ++j) {
      travel += double(R(j, i)) * double(ref.q_d(j) - in.joint_angle(j));
      width += std::abs(double(R(j, i))) * double(c.sheath.direction_band);
    }
    double s = std::clamp(travel / width, -1.0, 1.0);
    const double v = double(in.actuator_velocity(i));
    if (std::abs(v) > double(c.sheath.slide_velocity)) s = v > 0 ? 1.0 : -1.0;
    in.tension(i) =
        static_cast<typename C::Scalar>(double(in.tension(i)) * std::exp(-double(c.sheath.friction(i)) * s));
  }
  return in;
}

template <class C>
void reads_the_fingers_side() {
  using S = typename C::Scalar;
  typename C::Config with = valid_config<C>();
  with.sheath.friction << S(0.3), S(0.1), S(0), S(0.2);
  with.sheath.direction_band = S(0.01);
  typename C::Input in;
  in.tension << S(20), S(14), S(17), S(25);
  in.joint_angle << S(0.1), S(0.4), S(0.2);
  typename C::Reference ref;
  // On R2's arms tendon 0 travels in (s = 1), tendon 3 out (s = -1), and
  // tendon 1 within the band (s about 0.45); tendon 2 has no friction.
  ref.q_d << S(0.15), S(0.43), S(0.2);
  // Then tendon 3's actuator read reeling in at 2 mm/s (beyond the 1 mm/s
  // of slide_velocity): s = 1 however the error points; tendon 0's at
  // 0.5 mm/s, within it.
  for (const bool sliding : {false, true}) {
    SCOPED_TRACE(sliding);
    in.actuator_velocity << S(sliding ? 5e-4 : 0), S(0), S(0), S(sliding ? 2e-3 : 0);
    C a = make<C>(with);
    C b = make<C>(valid_config<C>());
    const typename C::Input fixed = corrected<C>(a.tda().map().R(), with, in, ref);
    ASSERT_LT(fixed.tension(0), in.tension(0) * S(0.75));
    if (sliding) {
      ASSERT_LT(fixed.tension(3), in.tension(3) * S(0.85));
    } else {
      ASSERT_GT(fixed.tension(3), in.tension(3) * S(1.2));
    }
    ASSERT_LT(fixed.tension(1), in.tension(1) * S(0.99));
    ASSERT_GT(fixed.tension(1), in.tension(1) * std::exp(S(-0.1)) * S(1.01));
    ASSERT_EQ(fixed.tension(2), in.tension(2));
    typename C::Output oa, ob;
    const double tol = std::is_same_v<S, float> ? 1e-4 : 1e-10;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(a.update(in, ref, oa), b.update(fixed, ref, ob));
      EXPECT_LT((oa.u - ob.u).cwiseAbs().maxCoeff(), S(tol) * (S(1) + ob.u.cwiseAbs().maxCoeff()));
      EXPECT_LT((oa.f_d - ob.f_d).cwiseAbs().maxCoeff(), S(tol) * ob.f_d.maxCoeff());
    }
    // Without the correction the command differs: the test can tell.
    C c = make<C>(valid_config<C>());
    typename C::Output oc;
    (void)c.update(in, ref, oc);
    EXPECT_GT((oc.u - ob.u).cwiseAbs().maxCoeff(), S(1e-3));
  }
  // Torque mode reads the cells as they are.
  ref.mode = tendon::ControlMode::torque;
  ref.tau_d << S(0.01), S(-0.02), S(0.005);
  C ta = make<C>(with), tb = make<C>(valid_config<C>());
  typename C::Output oa, ob;
  ASSERT_EQ(ta.update(in, ref, oa), tb.update(in, ref, ob));
  EXPECT_EQ(oa.u, ob.u);
}

TEST(Sheath, TheControllerReadsEachTensionAsTheFingersSide) {
  reads_the_fingers_side<tendon::JointSpaceController<3, double>>();
  reads_the_fingers_side<tendon::TendonSpaceController<3, double>>();
  reads_the_fingers_side<tendon::JointSpaceController<3, float>>();
  reads_the_fingers_side<tendon::TendonSpaceController<3, float>>();
}

TEST(Sheath, WithoutFrictionTheCommandIsTheLawsBitForBit) {
  using C = tendon::JointSpaceController<3, double>;
  C::Config other = valid_config<C>();
  other.sheath.direction_band = 0.5;  // a band alone changes nothing
  C a = make<C>(other), b = make<C>(valid_config<C>());
  C::Input in;
  in.tension << 20, 14, 17, 25;
  in.joint_angle << 0.1, 0.4, 0.2;
  C::Reference ref;
  ref.q_d << 0.3, 0.1, 0.2;
  C::Output oa, ob;
  for (int k = 0; k < 5; ++k) {
    ASSERT_EQ(a.update(in, ref, oa), b.update(in, ref, ob));
    EXPECT_EQ(oa.u, ob.u);
  }
}

TEST(Sheath, ACorrectedTickAllocatesNothing) {
  using C = tendon::JointSpaceController<3, float>;
  C::Config c = valid_config<C>();
  c.sheath.friction.setConstant(0.3F);
  C a = make<C>(c);
  C::Input in;
  in.tension << 20, 14, 17, 25;
  in.joint_angle << 0.1F, 0.4F, 0.2F;
  C::Reference ref;
  ref.q_d << 0.3F, 0.1F, 0.2F;
  C::Output out;
  TENDON_EXPECT_NO_ALLOCATION(for (int k = 0; k < 100; ++k)(void) a.update(in, ref, out));
}

TEST(Sheath, ANegativeOrNonFiniteFrictionAndAnEmptyBandAreRefused) {
  using C = tendon::JointSpaceController<3, double>;
  C::Config c = valid_config<C>();
  c.sheath.friction(2) = -0.1;
  EXPECT_EQ(C::check(c), tendon::ControllerConfigStatus::negative_gain);
  c.sheath.friction(2) = std::nan("");
  EXPECT_EQ(C::check(c), tendon::ControllerConfigStatus::not_finite);
  c = valid_config<C>();
  c.sheath.direction_band = 0.0;
  EXPECT_EQ(C::check(c), tendon::ControllerConfigStatus::bad_fault_limits);
}

}  // namespace
