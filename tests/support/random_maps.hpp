#pragma once
// Random tendon-controllable maps with a known null space, for property
// tests. The null-space direction is drawn first and R is built orthogonal
// to it, so the expected W is known independently of TendonMap.
//
// With TENDON_TEST_COMPILED_SUPPORT (the test binaries) every shape the
// tests use, N = 1..6 in float and double, is compiled once, in
// random_maps.cpp, instead of in every file that draws maps.

#include <cmath>
#include <random>

#include <Eigen/Core>
#include <Eigen/SVD>

namespace tendon_test {

template <int N, class Scalar>
struct RandomMap {
  Eigen::Matrix<Scalar, N, N + 1> R;  // [m]
  Eigen::Matrix<Scalar, N + 1, 1> w;  // unit, all positive, R w = 0 (by SVD of R as stored)
  double condition = 0.0;             // of R, computed in double
};

/// Draws a map whose null space direction has elements in [w_lo, 1] before
/// normalisation and whose condition number is at most max_condition.
/// Radii are of the order of a centimetre, as in a real finger.
template <int N, class Scalar>
RandomMap<N, Scalar> random_map(std::mt19937_64& rng, double max_condition = 30.0, double w_lo = 0.2) {
  std::uniform_real_distribution<double> uw(w_lo, 1.0);
  std::normal_distribution<double> nr(0.0, 0.006);
  using Md = Eigen::Matrix<double, N, N + 1>;
  using Vd = Eigen::Matrix<double, N + 1, 1>;
  for (;;) {
    Vd w;
    for (int i = 0; i < N + 1; ++i) w(i) = uw(rng);
    w.normalize();
    Md m;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N + 1; ++j) m(i, j) = nr(rng);
    const Md r = m - (m * w) * w.transpose();
    // A dynamic-size SVD compiles once for all N.
    RandomMap<N, Scalar> out;
    out.R = r.template cast<Scalar>();
    // The reference null vector comes from a full SVD of R as stored (after
    // rounding to Scalar): an algorithm independent of TendonMap's.
    const Eigen::MatrixXd rd = out.R.template cast<double>();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(rd, Eigen::ComputeFullV);
    const double cond = svd.singularValues()(0) / svd.singularValues()(N - 1);
    if (!(cond <= max_condition)) continue;
    Vd wr = svd.matrixV().col(N);
    if (wr.sum() < 0) wr = -wr;
    out.w = wr.template cast<Scalar>();
    out.condition = cond;
    return out;
  }
}

#if defined(TENDON_TEST_COMPILED_SUPPORT)
#define TENDON_TEST_RANDOM_MAP(N, S) extern template RandomMap<N, S> random_map<N, S>(std::mt19937_64&, double, double);
TENDON_TEST_RANDOM_MAP(1, double)
TENDON_TEST_RANDOM_MAP(2, double)
TENDON_TEST_RANDOM_MAP(3, double)
TENDON_TEST_RANDOM_MAP(4, double)
TENDON_TEST_RANDOM_MAP(5, double)
TENDON_TEST_RANDOM_MAP(6, double)
TENDON_TEST_RANDOM_MAP(1, float)
TENDON_TEST_RANDOM_MAP(2, float)
TENDON_TEST_RANDOM_MAP(3, float)
TENDON_TEST_RANDOM_MAP(4, float)
TENDON_TEST_RANDOM_MAP(5, float)
TENDON_TEST_RANDOM_MAP(6, float)
#undef TENDON_TEST_RANDOM_MAP
#endif

}  // namespace tendon_test
