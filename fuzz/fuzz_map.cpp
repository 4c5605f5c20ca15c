// libFuzzer harness: tendon map construction, TendonMap<N, S>::create, for
// N = 1, 2, 3 in double and N = 3 in float, on arbitrary R.
//
// Invariants:
// - the status has a name, and a map exists exactly when it is ok;
// - R with a NaN or an infinity is refused as not_finite;
// - an accepted map has finite members, W all-positive and of unit length,
//   R W^T = 0, W R^+ = 0 and R R^+ = I (the blocks of P P^-1 = I) to within a rounding allowance
//   that grows with cond(R)^2, and W agrees with an SVD null vector;
// - out_of_range exactly when the largest entry of R R^T leaves the normal
//   range of S (R is sometimes scaled by a power of two to reach its edges);
// - a map that is clearly tendon-controllable by an independent SVD (well
//   conditioned, null vector far from a sign change, R R^T well inside the
//   normal range) is accepted.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include <Eigen/Dense>
#include <tendon/tendon_map.hpp>

#include "fuzz_support.hpp"

namespace {

using tendon_fuzz::Reader;

template <int N, class S>
void check_map(Reader& rd) {
  using Map = tendon::TendonMap<N, S>;
  typename Map::RMatrix R;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N + 1; ++j) R(i, j) = rd.scalar<S>(S(0.01));
  // Sometimes the whole map at another scale, a power of two (exact while
  // in range), so that the edges of the accepted range are reached.
  if (rd.flag()) {
    constexpr int kExp = std::numeric_limits<S>::max_exponent;
    const int k = static_cast<int>((unsigned(rd.byte()) | (unsigned(rd.byte()) << 8)) % unsigned(2 * kExp + 1)) - kExp;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N + 1; ++j) R(i, j) = std::ldexp(R(i, j), k);
  }

  tendon::MapStatus st = tendon::MapStatus::ok;
  const auto map = Map::create(R, &st);
  const char* name = tendon::to_string(st);
  TENDON_FUZZ_CHECK(std::strcmp(name, "unknown") != 0, "status without a name");
  TENDON_FUZZ_CHECK(map.has_value() == (st == tendon::MapStatus::ok), "map present %d, status %s", map.has_value(),
                    name);
  TENDON_FUZZ_CHECK(Map::check(R) == st, "check() and create() disagree");
  if (!R.allFinite()) {
    TENDON_FUZZ_CHECK(st == tendon::MapStatus::not_finite, "non-finite R gave %s", name);
    return;
  }

  // out_of_range exactly when the largest row norm squared (the largest
  // entry of R R^T, in long double: no overflow) leaves the normal range of
  // S, up to the rounding of that sum.
  long double rn2 = 0;
  for (int i = 0; i < N; ++i) {
    long double sum = 0;
    for (int j = 0; j < N + 1; ++j) sum += static_cast<long double>(R(i, j)) * static_cast<long double>(R(i, j));
    rn2 = std::max(rn2, sum);
  }
  const long double lo = std::numeric_limits<S>::min(), hi = std::numeric_limits<S>::max();
  const bool outside = rn2 > hi * 1.001L || (rn2 > 0 && rn2 < lo * 0.999L);
  const bool inside = rn2 < hi * 0.999L && rn2 > lo * 1.001L;
  if (outside) TENDON_FUZZ_CHECK(st == tendon::MapStatus::out_of_range, "largest |row|^2 %Lg gave %s", rn2, name);
  if (inside) TENDON_FUZZ_CHECK(st != tendon::MapStatus::out_of_range, "largest |row|^2 %Lg gave %s", rn2, name);
  if (rn2 == 0) TENDON_FUZZ_CHECK(st == tendon::MapStatus::rank_deficient, "R = 0 gave %s", name);
  if (st == tendon::MapStatus::out_of_range) return;

  // The independent reference: a double SVD of R as given, scaled by a
  // power of two (exact) so that its largest entry is about 1.
  int e = 0;
  static_cast<void>(std::frexp(static_cast<double>(R.cwiseAbs().maxCoeff()), &e));
  const double unit = std::ldexp(1.0, -e);
  const Eigen::MatrixXd rd_ = R.template cast<double>();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(rd_ * unit, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues() / unit;
  const double smax = sv(0);
  const double smin = sv(N - 1);
  const double cond = smin > 0 ? smax / smin : std::numeric_limits<double>::infinity();
  Eigen::VectorXd w_svd = svd.matrixV().col(N);
  if (w_svd.sum() < 0) w_svd = -w_svd;
  const double eps = static_cast<double>(std::numeric_limits<S>::epsilon());
  const double cond2 = cond * cond;

  if (!map) {
    // Refusal of a map that is clearly fine would be a bug. "Clearly":
    // magnitudes far from under- and overflow of R R^T, cond(R)^2 well
    // inside the rank threshold (64 eps), and every null-vector element
    // well above the positivity threshold (16 eps cond^2).
    const bool moderate = rn2 < hi / 1e3L && rn2 > lo * 1e3L;
    const bool clearly_full_rank = cond2 * 64.0 * eps < 1e-3;
    const bool clearly_positive = w_svd.minCoeff() > 1e3 * 16.0 * eps * cond2 && w_svd.minCoeff() > 1e-6;
    TENDON_FUZZ_CHECK(!(moderate && clearly_full_rank && clearly_positive),
                      "refused (%s) a map with cond %g and min w %g", name, cond, w_svd.minCoeff());
    return;
  }

  // Accepted.
  TENDON_FUZZ_CHECK(map->W().allFinite() && map->P().allFinite() && map->P_inverse().allFinite() &&
                        map->pseudo_inverse().allFinite() && map->RRt().allFinite(),
                    "accepted map with non-finite members");
  TENDON_FUZZ_CHECK(map->W().minCoeff() > S(0), "W not all-positive: min %g", static_cast<double>(map->W().minCoeff()));
  TENDON_FUZZ_CHECK(std::abs(static_cast<double>(map->W().norm()) - 1.0) < 16 * eps, "|W| = %.17g",
                    static_cast<double>(map->W().norm()));
  TENDON_FUZZ_CHECK(std::isfinite(map->w_ratio()) && map->w_ratio() >= S(1), "w_ratio %g",
                    static_cast<double>(map->w_ratio()));
  // Rounding allowance: the null vector and R^+ are accurate to about
  // eps cond^2 (relative); 256 covers the constants of the LDL^T solve.
  const double tol = 256.0 * eps * cond2;
  if (tol < 1e-2) {
    const Eigen::VectorXd w = map->W().transpose().template cast<double>();
    const double rw = (rd_ * unit * w).norm() / (smax * unit);
    TENDON_FUZZ_CHECK(rw < tol, "|R W^T| / |R| = %g, allowance %g (cond %g)", rw, tol, cond);
    TENDON_FUZZ_CHECK((w - w_svd).cwiseAbs().maxCoeff() < tol, "W differs from the SVD null vector by %g (cond %g)",
                      (w - w_svd).cwiseAbs().maxCoeff(), cond);
    // P P^-1 = I block by block, each relative to its own scale (R and R^+
    // scale as s and 1/s): R R^+ = I, R w = 0 (above), W R^+ = 0, W w = 1.
    const Eigen::MatrixXd pinv = map->pseudo_inverse().template cast<double>();
    const double e1 = (w.transpose() * pinv).cwiseAbs().maxCoeff() * smin;
    TENDON_FUZZ_CHECK(e1 < tol, "|W R^+| |R^+|^-1 = %g, allowance %g (cond %g)", e1, tol, cond);
    TENDON_FUZZ_CHECK((map->P_inverse().template leftCols<N>() - map->pseudo_inverse()).cwiseAbs().maxCoeff() == S(0) &&
                          (map->P().template topRows<N>() - R).cwiseAbs().maxCoeff() == S(0),
                      "P or P^-1 is not assembled from R, W and R^+");
    const Eigen::MatrixXd rp = rd_ * pinv;
    const double e2 = (rp - Eigen::MatrixXd::Identity(N, N)).cwiseAbs().maxCoeff();
    TENDON_FUZZ_CHECK(e2 < tol, "|R R^+ - I| = %g, allowance %g (cond %g)", e2, tol, cond);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader rd(data, size);
  switch (rd.choice(4)) {
    case 0: check_map<1, double>(rd); break;
    case 1: check_map<2, double>(rd); break;
    case 2: check_map<3, double>(rd); break;
    default: check_map<3, float>(rd); break;
  }
  return 0;
}
