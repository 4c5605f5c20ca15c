// tendon::design_gains on random maps of one shape N (TENDON_TEST_SHAPE_N,
// compiled once per N by tests/CMakeLists.txt), in double and float,
// against the poles that a dynamic, non-symmetric eigen-solver gives for
// the matrices of (27) and (33) as the paper writes them
// (support/gain_reference.cpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <tendon/gain_design.hpp>

#include "gain_reference.hpp"
#include "random.hpp"
#include "random_maps.hpp"

#ifndef TENDON_TEST_SHAPE_N
#error "compile with TENDON_TEST_SHAPE_N (1..6): tests/CMakeLists.txt does"
#endif

namespace {

using tendon::ActuatorModel;
using tendon::GainDesign;
using tendon::GainDesignStatus;
using tendon::GainTargets;
using tendon_test::log_uniform;
using tendon_test::max_rel;
using tendon_test::Reference;
using tendon_test::reference;
using tendon_test::rel;

// Largest error of got against want in units of cond2 |want_i| + max_i
// |want_i|: the first term is the Jacobi solve's (relative to each
// eigenvalue, the condition of R R^T), the second the reference
// non-symmetric solve's (relative to the largest).
template <class A>
double max_scaled_error(const A& got, const Eigen::VectorXd& want, double cond2) {
  const double top = want.cwiseAbs().maxCoeff();
  double worst = 0;
  for (Eigen::Index i = 0; i < want.size(); ++i)
    worst = std::max(worst, std::abs(double(got(i)) - want(i)) / (cond2 * std::abs(want(i)) + top));
  return worst;
}

template <int N, class S>
void check_random_shape(double kp_tol) {
  constexpr double kEps = std::numeric_limits<S>::epsilon();
  auto rng = tendon_test::make_rng(0x6a1d + std::uint64_t(N) * 17 + (sizeof(S) == 4 ? 1000u : 0u));
  const int cases = tendon_test::random_cases() / 4;
  double worst_kp = 0, worst_pole = 0;
  for (int c = 0; c < cases; ++c) {
    const auto rm = tendon_test::random_map<N, S>(rng);
    const auto map = tendon::TendonMap<N, S>::create(rm.R);
    ASSERT_TRUE(map.has_value()) << "N = " << N << ", case " << c;
    Eigen::Matrix<S, N, 1> K;
    GainTargets<N, S> t;
    for (int j = 0; j < N; ++j) {
      K(j) = S(log_uniform(rng, 0.05, 1.0));
      t.joint_poles(j) = S(log_uniform(rng, 0.5, 20.0));
    }
    ActuatorModel<S> a;
    a.dc_gain = S(log_uniform(rng, 1e-3, 1e-2));
    a.tendon_stiffness = S(log_uniform(rng, 1e4, 1e5));
    a.mechanical_pole = S(300);
    if (c % 2 == 1) t.kd = S(log_uniform(rng, 0.5, 2.0) / double(a.dc_gain));
    if (c % 3 == 1) t.internal_pole = S(log_uniform(rng, 5.0, 200.0));
    GainDesign<N, S> d;
    ASSERT_EQ(tendon::design_gains(*map, a, K, t, d), GainDesignStatus::ok) << "N = " << N << ", case " << c;
    const Reference r = reference(*map, a, K, t);
    const std::string where = "N = " + std::to_string(N) + ", case " + std::to_string(c);
    // Each k_pj gives its wanted pole, k_pj K_j / (G(0)^-1 + k_d), in double.
    for (int j = 0; j < N; ++j) {
      const double pole = double(d.joint.kp(j)) * double(K(j)) / r.b;
      worst_kp = std::max(worst_kp, rel(pole, double(t.joint_poles(j))));
      ASSERT_LT(rel(pole, double(t.joint_poles(j))), kp_tol) << where << ", joint " << j;
    }
    ASSERT_LT(max_rel(d.joint_space_poles, t.joint_poles.template cast<double>()), kp_tol) << where;
    ASSERT_LT(rel(double(d.joint.kd), r.b - 1.0 / double(a.dc_gain)), kp_tol) << where;
    // The eigenvalues, within 64 eps of max_scaled_error's scale.
    const double cond2 = rm.condition * rm.condition;
    const double tol = 64 * kEps;
    ASSERT_LT(r.max_imag, 1e-9) << where;
    const double e1 = max_scaled_error(d.tendon_space_poles, r.tendon_poles, cond2);
    const double e2 = max_scaled_error(d.torque_loop_poles, r.torque_poles, cond2);
    worst_pole = std::max({worst_pole, e1, e2});
    ASSERT_LT(e1, tol) << where << "\n" << d.tendon_space_poles.transpose() << "\n" << r.tendon_poles.transpose();
    ASSERT_LT(e2, tol) << where << "\n" << d.torque_loop_poles.transpose() << "\n" << r.torque_poles.transpose();
    // The tendon-space k_p puts the fastest pole of (27) at max_j p_j.
    const double rel_tol = tol * (cond2 + 1);
    ASSERT_LT(rel(double(d.tendon_space_poles(N - 1)), double(t.joint_poles.maxCoeff())), rel_tol) << where;
    ASSERT_LT(rel(double(d.tendon.kp), r.kp_tendon), rel_tol) << where;
    ASSERT_LT(rel(double(d.tension_pole), r.tension_pole), rel_tol) << where;
    ASSERT_LT(rel(double(d.joint.kp_internal), r.kp_internal), rel_tol) << where;
    ASSERT_LT(rel(double(d.internal_pole), r.internal_pole), rel_tol) << where;
    for (int i = 1; i < N; ++i) ASSERT_LE(d.tendon_space_poles(i - 1), d.tendon_space_poles(i)) << where;
    for (int i = 1; i < N; ++i) ASSERT_LE(d.torque_loop_poles(i - 1), d.torque_loop_poles(i)) << where;
  }
  const std::string shape = std::to_string(N) + (sizeof(S) == 4 ? "f" : "d");
  ::testing::Test::RecordProperty("worst_kp_rel_in_eps_" + shape, std::to_string(worst_kp / kEps));
  ::testing::Test::RecordProperty("worst_pole_error_in_eps_" + shape, std::to_string(worst_pole / kEps));
}

// k_pj: a handful of roundings (1e-9 leaves room in double; 1e-5 is some
// 80 eps in float). The eigenvalues: see max_scaled_error (cond(R) <= 30).
constexpr double kKpTolD = 1e-9, kKpTolF = 1e-5;

#define TENDON_TEST_CAT2(a, b) a##b
#define TENDON_TEST_CAT(a, b) TENDON_TEST_CAT2(a, b)

TEST(GainDesignRandom, TENDON_TEST_CAT(PolesWhereTheAnalysisSaysInDoubleForN, TENDON_TEST_SHAPE_N)) {
  check_random_shape<TENDON_TEST_SHAPE_N, double>(kKpTolD);
}

TEST(GainDesignRandom, TENDON_TEST_CAT(PolesWhereTheAnalysisSaysInFloatForN, TENDON_TEST_SHAPE_N)) {
  check_random_shape<TENDON_TEST_SHAPE_N, float>(kKpTolF);
}

}  // namespace
