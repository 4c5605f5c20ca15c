// libFuzzer harness: one tension distribution algorithm (the harness's
// fuzz_tda_algorithm.cpp, built with TENDON_FUZZ_ALGORITHM = exact | paper
// | simplex, names it; this file is compiled once for all three), in double and
// float, on the R2 map or an arbitrary one, with arbitrary limits and
// torques.
//
// Invariants:
// - limits are accepted exactly when they are finite, f_max <= max / 4 *
//   min w, 0 <= f_min < f_max and f_max >= f_min * max w / min w, (15);
// - every output is finite and 0 <= alpha <= 1, whatever the status;
// - ok / scaled: f_min <= f <= f_max exactly and R f = alpha tau* to within
//   a rounding allowance; ok means alpha = 1;
// - invalid_input: alpha = 0, f = t w with min f = f_min; only for a torque
//   that is not finite or that overflows v = R^+ tau* or u = v / w;
// - exact never reports capped.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include <Eigen/Dense>
#include <tendon/presets.hpp>
#include <tendon/tension_distribution.hpp>

#include "fuzz_support.hpp"

namespace tendon_fuzz {
extern const tendon::Algorithm kTdaAlgorithm;  // fuzz_tda_algorithm.cpp
}  // namespace tendon_fuzz

namespace {

using tendon_fuzz::Reader;
const tendon::Algorithm kAlgorithm = tendon_fuzz::kTdaAlgorithm;

template <class S>
void check_tda(Reader& rd) {
  using Map = tendon::TendonMap<3, S>;
  using Tda = tendon::TensionDistribution<3, S>;
  typename Map::RMatrix R = tendon::presets::r2_index_radii<S>();
  if (rd.choice(4) == 0) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) R(i, j) = rd.scalar<S>(S(0.01));
  }
  const auto map = Map::create(R);
  if (!map) return;  // the map harness covers refusals

  const tendon::TensionLimits<S> lim{rd.scalar<S>(S(10)), rd.scalar<S>(S(100))};
  const int cap = static_cast<int>(rd.byte()) - 8;  // -8 .. 247: below 1, the default, beyond useful
  tendon::LimitsStatus ls = tendon::LimitsStatus::ok;
  const auto tda = Tda::create(*map, lim, tendon::TdaSettings{kAlgorithm, cap}, &ls);
  const bool want_ok = std::isfinite(lim.f_min) && std::isfinite(lim.f_max) &&
                       lim.f_max <= std::numeric_limits<S>::max() / S(4) * map->W().minCoeff() && lim.f_min >= S(0) &&
                       lim.f_min < lim.f_max && lim.f_max >= lim.f_min * map->w_ratio();
  TENDON_FUZZ_CHECK(tda.has_value() == want_ok && (ls == tendon::LimitsStatus::ok) == want_ok,
                    "limits [%g, %g] gave %s", static_cast<double>(lim.f_min), static_cast<double>(lim.f_max),
                    tendon::to_string(ls));
  if (!tda) return;

  typename Tda::JointVector tau;
  for (int i = 0; i < 3; ++i) tau(i) = rd.scalar<S>(S(1));
  typename Tda::Result r;
  r.f.setConstant(std::numeric_limits<S>::quiet_NaN());  // every field must be written
  r.alpha = r.t = std::numeric_limits<S>::quiet_NaN();
  r.iterations = -1;
  const tendon::SolveStatus st = tda->solve(tau, r);
  const char* name = tendon::to_string(st);
  if (std::getenv("TENDON_FUZZ_VERBOSE") != nullptr) {
    std::fprintf(stderr, "%s R = [", sizeof(S) == 4 ? "float" : "double");
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) std::fprintf(stderr, " %.17g", static_cast<double>(R(i, j)));
    std::fprintf(stderr, " ]\nlimits [%.17g, %.17g] cap %d\ntau = %.17g %.17g %.17g\n", static_cast<double>(lim.f_min),
                 static_cast<double>(lim.f_max), cap, static_cast<double>(tau(0)), static_cast<double>(tau(1)),
                 static_cast<double>(tau(2)));
    std::fprintf(stderr, "%s: alpha %.9g t %.9g iterations %d f = %.9g %.9g %.9g %.9g\n", name,
                 static_cast<double>(r.alpha), static_cast<double>(r.t), r.iterations, static_cast<double>(r.f(0)),
                 static_cast<double>(r.f(1)), static_cast<double>(r.f(2)), static_cast<double>(r.f(3)));
  }
  // The status is the return value alone; every field of the result is written.
  TENDON_FUZZ_CHECK(r.iterations >= 0, "iterations %d left unwritten (%s)", r.iterations, name);
  TENDON_FUZZ_CHECK(r.f.allFinite() && std::isfinite(r.alpha) && std::isfinite(r.t), "non-finite output (%s)", name);
  TENDON_FUZZ_CHECK(r.alpha >= S(0) && r.alpha <= S(1), "alpha %g (%s)", static_cast<double>(r.alpha), name);
  if (kAlgorithm == tendon::Algorithm::exact)
    TENDON_FUZZ_CHECK(st != tendon::SolveStatus::capped, "exact reported capped");

  // v = R^+ tau* and u_i = v_i / w_i in double: either overflowing in S is
  // what invalid_input is for (u comes first on a map with a small w_i).
  const Eigen::Vector3d tau_d = tau.template cast<double>();
  const Eigen::Vector4d v = map->pseudo_inverse().template cast<double>() * tau_d;
  const Eigen::Vector4d u = v.cwiseQuotient(map->W().transpose().template cast<double>());
  const double big = static_cast<double>(std::numeric_limits<S>::max()) / 1e3;
  const bool solvable = tau_d.allFinite() && u.allFinite() && u.cwiseAbs().maxCoeff() < big;
  if (!tau_d.allFinite())
    TENDON_FUZZ_CHECK(st == tendon::SolveStatus::invalid_input, "non-finite torque gave %s", name);
  if (kAlgorithm == tendon::Algorithm::exact && solvable)
    TENDON_FUZZ_CHECK(st != tendon::SolveStatus::invalid_input, "finite torque (|u| %g) refused",
                      u.cwiseAbs().maxCoeff());

  const double f_min = static_cast<double>(lim.f_min), f_max = static_cast<double>(lim.f_max);
  const Eigen::Vector4d f = r.f.template cast<double>();
  if (st == tendon::SolveStatus::invalid_input) {
    TENDON_FUZZ_CHECK(r.alpha == S(0) && r.iterations == 0, "invalid_input with alpha %g",
                      static_cast<double>(r.alpha));
    TENDON_FUZZ_CHECK(f.minCoeff() >= f_min && f.maxCoeff() <= f_max, "safe output outside [%g, %g]", f_min, f_max);
    const double eps = static_cast<double>(std::numeric_limits<S>::epsilon());
    TENDON_FUZZ_CHECK(std::abs(f.minCoeff() - f_min) <= 16 * eps * f_max, "safe output min f %g, f_min %g",
                      f.minCoeff(), f_min);
    return;
  }
  if (st == tendon::SolveStatus::capped) return;  // the paper's last iterate, as computed

  TENDON_FUZZ_CHECK(f.minCoeff() >= f_min && f.maxCoeff() <= f_max, "f outside [%g, %g]: %g .. %g (%s)", f_min, f_max,
                    f.minCoeff(), f.maxCoeff(), name);
  TENDON_FUZZ_CHECK((st == tendon::SolveStatus::ok) == (r.alpha == S(1)), "%s with alpha %.17g", name,
                    static_cast<double>(r.alpha));
  // R f = alpha tau*. Each f_i carries a few ulps of the largest term that
  // formed it (alpha v_i, t w_i, or f_max, by the clamp), and R R^+ is the
  // identity to about eps cond(R)^2; R turns them into torques.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(R.template cast<double>()));
  const double cond = svd.singularValues()(0) / svd.singularValues()(2);
  const double alpha = static_cast<double>(r.alpha);
  const double terms = std::max({f_max, std::abs(static_cast<double>(r.t)), alpha * v.cwiseAbs().maxCoeff()});
  const double eps = static_cast<double>(std::numeric_limits<S>::epsilon());
  // Near the bottom of the range an f_i (a subnormal f_max) or alpha (a
  // huge tau*) is only good to a few steps of the smallest subnormal of S:
  // that floor is added.
  const double sub = static_cast<double>(std::numeric_limits<S>::denorm_min());
  const double floor = 16.0 * sub * R.template cast<double>().cwiseAbs().rowwise().sum().maxCoeff() +
                       16.0 * sub * tau_d.cwiseAbs().maxCoeff() + 4.0 * std::numeric_limits<double>::denorm_min();
  // The simplex's own f can lie outside the box by up to 1024 ulps of the
  // terms that form it before it hands over to the closed form (its
  // contract, include/tendon/tension_distribution.hpp); the clamp's move
  // then shows in R f through R's largest row sum.
  const double w_max = static_cast<double>(map->W().maxCoeff());
  const double clamp = kAlgorithm == tendon::Algorithm::simplex
                           ? 1024.0 * eps *
                                 (alpha * v.cwiseAbs().maxCoeff() + std::abs(static_cast<double>(r.t)) * w_max) *
                                 R.template cast<double>().cwiseAbs().rowwise().sum().maxCoeff()
                           : 0.0;
  const double tol = 64.0 * eps * cond * cond * svd.singularValues()(0) * terms + floor + clamp;
  const Eigen::Vector3d err = R.template cast<double>() * f - alpha * tau_d;
  TENDON_FUZZ_CHECK(err.cwiseAbs().maxCoeff() <= tol, "|R f - alpha tau*| = %g > %g (%s, alpha %g, cond %g)",
                    err.cwiseAbs().maxCoeff(), tol, name, alpha, cond);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader rd(data, size);
  if (rd.flag())
    check_tda<double>(rd);
  else
    check_tda<float>(rd);
  return 0;
}
