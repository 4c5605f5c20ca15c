#pragma once
// Randomized properties of TensionDistribution, shared by the double and
// float test binaries: every algorithm against the brute-force vertex
// reference and GLPK, on random maps N = 1..6 with random limits and
// torques inside and far outside the feasible set.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <optional>
#include <string>
#include <type_traits>

#include <gtest/gtest.h>
#include <tendon/tension_distribution.hpp>

#include "alloc_probe.hpp"
#include "random.hpp"
#include "random_maps.hpp"
#include "tda_reference.hpp"

namespace tendon_test {

template <int N, class Scalar>
struct Shape {
  static constexpr int n = N;
  using scalar = Scalar;
};

/// Tolerances against the double reference, per scalar.
///
/// double: the figures, alpha to 1e-9 and f, t to 1e-7 f_max. The
/// solvers' own rounding is a few ulps of f_max; the slack covers the
/// conditioning of alpha = c / (u_j - u_i) for near-parallel constraints.
///
/// float: the float map is the double one rounded, and its R^+ comes from
/// a float LDL^T of R R^T, so v carries a relative error of about
/// eps_f cond(R)^2 (cond <= 10 in the float tests: ~1e-5); alpha and f
/// inherit it, times the conditioning above. 2e-3 on alpha and 2e-3 f_max on
/// f and t bound what 100k cases per shape showed (under 4e-4) with margin.
template <class Scalar>
struct Tolerances;
template <>
struct Tolerances<double> {
  static constexpr double alpha = 1e-9;
  static constexpr double f_rel = 1e-7;         // of f_max
  static constexpr double torque_rel = 1e-10;   // of |R| f_max
  static constexpr double ref_feas_rel = 1e-11; // vertex test slack, of f_max
  static constexpr double max_condition = 30.0;
};
template <>
struct Tolerances<float> {
  static constexpr double alpha = 2e-3;
  static constexpr double f_rel = 2e-3;
  static constexpr double torque_rel = 1e-5;
  static constexpr double ref_feas_rel = 1e-5;
  static constexpr double max_condition = 10.0;
};

/// Random limits that satisfy (15): f_min = 0 in 10% of the cases, (15)
/// with equality in 10%, otherwise f_max = f_min ratio (1 + U(0.01, 5)).
template <int N, class S>
tendon::TensionLimits<S> draw_limits(std::mt19937_64& rng, const tendon::TendonMap<N, S>& map) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double kind = u01(rng);
  S f_min = S(0);
  if (kind >= 0.1) f_min = static_cast<S>(0.5 + 19.5 * u01(rng));
  S f_max;
  if (f_min == S(0)) {
    f_max = static_cast<S>(1.0 + 199.0 * u01(rng));
  } else if (kind < 0.2) {
    f_max = map.min_f_max(f_min);  // (15) with equality
  } else {
    f_max = static_cast<S>(static_cast<double>(map.min_f_max(f_min)) * (1.01 + 4.0 * u01(rng)));
  }
  return {f_min, f_max};
}

enum class TorqueKind { feasible, outside, far_outside, special };

/// Random torques: R f for f in the box (feasible, alpha = 1), that times
/// U(1, 3) (just outside), a Gaussian direction of 1 to 1000 times the
/// finger's strength (far outside), and specials (zero, one joint, tiny).
template <int N, class S>
typename tendon::TendonMap<N, S>::JointVector draw_torque(std::mt19937_64& rng, const tendon::TendonMap<N, S>& map,
                                                          const tendon::TensionLimits<S>& lim, TorqueKind& kind) {
  using JV = typename tendon::TendonMap<N, S>::JointVector;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const double k = u01(rng);
  const Eigen::Matrix<double, N, N + 1> r = map.R().template cast<double>();
  const double fmin = static_cast<double>(lim.f_min);
  const double fmax = static_cast<double>(lim.f_max);
  Eigen::Matrix<double, N + 1, 1> f;
  for (int i = 0; i < N + 1; ++i) f(i) = fmin + (fmax - fmin) * (0.02 + 0.96 * u01(rng));
  if (k < 0.3) {
    kind = TorqueKind::feasible;
    return (r * f).template cast<S>();
  }
  if (k < 0.6) {
    kind = TorqueKind::outside;
    return (r * f * (1.0 + 2.0 * u01(rng))).template cast<S>();
  }
  if (k < 0.93) {
    kind = TorqueKind::far_outside;
    Eigen::Matrix<double, N, 1> d;
    for (int i = 0; i < N; ++i) d(i) = g(rng);
    const double strength = r.cwiseAbs().maxCoeff() * fmax;
    return (d.normalized() * strength * std::pow(10.0, 3.0 * u01(rng))).template cast<S>();
  }
  kind = TorqueKind::special;
  const int which = static_cast<int>(u01(rng) * 3.0);
  if (which == 0) return JV::Zero();
  if (which == 1) {
    JV tau = JV::Zero();
    tau(static_cast<int>(u01(rng) * N) % N) = static_cast<S>((u01(rng) - 0.5) * 20.0);
    return tau;
  }
  return (r * f * 1e-9).template cast<S>();
}

/// Largest errors seen, for the report printed when TENDON_TDA_VERBOSE is set.
struct ErrorStats {
  double alpha = 0, f = 0, t = 0, torque = 0;
  long cases = 0, scaled = 0;
  void print(const char* what) const {
    if (std::getenv("TENDON_TDA_VERBOSE") == nullptr) return;
    std::printf("%s: %ld cases (%ld scaled): max |d alpha| %.3g, max |d f|/f_max %.3g, max |d t|/f_max %.3g, "
                "max torque residual %.3g\n",
                what, cases, scaled, alpha, f, t, torque);
  }
};

/// Checks one solution against the reference and the invariants of
/// Problem 1. Returns false (after reporting) on the first failure.
template <int N, class S>
void expect_solution(const tendon::TendonMap<N, S>& map, const tendon::TensionLimits<S>& lim,
                     const typename tendon::TendonMap<N, S>::JointVector& tau, const tendon::TdaResult<N, S>& res,
                     const ReferenceSolution& ref, const RangeAndNull& vw, const std::string& what,
                     ErrorStats& stats) {
  using Tol = Tolerances<S>;
  const double fmin = static_cast<double>(lim.f_min);
  const double fmax = static_cast<double>(lim.f_max);
  const Eigen::Matrix<double, N, N + 1> r = map.R().template cast<double>();
  const Eigen::Matrix<double, N + 1, 1> f = res.f.template cast<double>();
  const double alpha = static_cast<double>(res.alpha);
  ASSERT_TRUE(res.status == tendon::SolveStatus::ok || res.status == tendon::SolveStatus::scaled)
      << what << ": status " << tendon::to_string(res.status);
  // Bounds hold exactly (the solvers clamp after a verified solve).
  EXPECT_GE(res.f.minCoeff(), lim.f_min) << what;
  EXPECT_LE(res.f.maxCoeff(), lim.f_max) << what;
  EXPECT_GE(res.alpha, S(0)) << what;
  EXPECT_LE(res.alpha, S(1)) << what;
  EXPECT_EQ(res.status == tendon::SolveStatus::ok, res.alpha == S(1)) << what;
  // R f = alpha tau*.
  const double torque_err = (r * f - alpha * tau.template cast<double>()).cwiseAbs().maxCoeff();
  const double torque_scale = r.cwiseAbs().maxCoeff() * fmax;
  EXPECT_LE(torque_err, Tol::torque_rel * torque_scale) << what;
  // The reference optimum.
  const double da = std::abs(alpha - ref.alpha);
  const double df = (f - ref.f).cwiseAbs().maxCoeff() / fmax;
  const double dt = std::abs(static_cast<double>(res.t) - ref.t) / fmax;
  EXPECT_LE(da, Tol::alpha) << what << ": alpha " << alpha << " vs " << ref.alpha;
  EXPECT_LE(df, Tol::f_rel) << what << ": f " << f.transpose() << " vs " << ref.f.transpose();
  EXPECT_LE(dt, Tol::f_rel) << what << ": t " << res.t << " vs " << ref.t;
  // t least: some tendon is at f_min (else t could be lowered).
  EXPECT_LE(f.minCoeff() - fmin, Tol::f_rel * fmax) << what;
  // alpha greatest: a slightly larger scale is infeasible (L > U).
  if (alpha < 1.0 - 1e3 * Tol::alpha) {
    const double bumped = alpha + 1e2 * Tol::alpha;
    const auto lu = t_interval(vw, bumped, fmin, fmax);
    EXPECT_GT(lu.first, lu.second) << what << ": alpha " << alpha << " is not the greatest";
  }
  stats.alpha = std::max(stats.alpha, da);
  stats.f = std::max(stats.f, df);
  stats.t = std::max(stats.t, dt);
  stats.torque = std::max(stats.torque, torque_err / torque_scale);
}

/// Every algorithm against the vertex reference on random cases.
template <int N, class S>
void run_random_agreement(std::uint64_t salt, int cases) {
  using Tda = tendon::TensionDistribution<N, S>;
  using Tol = Tolerances<S>;
  auto rng = make_rng(salt);
  ErrorStats stats[3];
  const tendon::Algorithm algorithms[3] = {tendon::Algorithm::exact, tendon::Algorithm::paper,
                                           tendon::Algorithm::simplex};
  for (int c = 0; c < cases; ++c) {
    const auto rm = random_map<N, S>(rng, Tol::max_condition);
    const auto map = tendon::TendonMap<N, S>::create(rm.R);
    ASSERT_TRUE(map.has_value());
    const auto lim = draw_limits<N, S>(rng, *map);
    TorqueKind kind{};
    const auto tau = draw_torque<N, S>(rng, *map, lim, kind);
    const Eigen::MatrixXd rd = map->R().template cast<double>();
    const Eigen::VectorXd taud = tau.template cast<double>();
    const double fmin = static_cast<double>(lim.f_min);
    const double fmax = static_cast<double>(lim.f_max);
    const ReferenceSolution ref = reference_by_vertices(rd, taud, fmin, fmax, Tol::ref_feas_rel * fmax);
    ASSERT_TRUE(ref.ok) << "case " << c;
    const RangeAndNull vw = range_and_null(rd, taud);
    if (kind == TorqueKind::feasible && !std::is_same<S, float>::value) {
      EXPECT_EQ(ref.alpha, 1.0) << "case " << c << ": R f with f inside the box must be feasible";
    }
    for (int a = 0; a < 3; ++a) {
      // The paper algorithm with a cap it never needs: it must reach the optimum.
      const auto tda = Tda::create(*map, lim, algorithms[a], Tda::kMaxUsefulIterations);
      ASSERT_TRUE(tda.has_value());
      typename Tda::Result res;
      const auto st = tda->solve(tau, res);
      EXPECT_EQ(st, res.status);
      const std::string what = std::string(tendon::to_string(algorithms[a])) + " case " + std::to_string(c) +
                               " (kind " + std::to_string(static_cast<int>(kind)) + ", f_min " +
                               std::to_string(fmin) + ", f_max " + std::to_string(fmax) + ")";
      expect_solution<N, S>(*map, lim, tau, res, ref, vw, what, stats[a]);
      // R f for an f 2% inside the box is met in full: alpha is exactly 1.
      if (kind == TorqueKind::feasible) {
        EXPECT_EQ(res.status, tendon::SolveStatus::ok) << what;
      }
      ++stats[a].cases;
      if (res.status == tendon::SolveStatus::scaled) ++stats[a].scaled;
      if (::testing::Test::HasFailure()) {
        ADD_FAILURE() << "stopping at the first failing case; R =\n" << map->R() << "\ntau = " << tau.transpose();
        return;
      }
      if (algorithms[a] == tendon::Algorithm::paper) {
        // With the R2 cap of 3: whenever it stops inside the bounds its
        // answer is the optimum (section 5.1); otherwise it says capped.
        const auto tda3 = Tda::create(*map, lim, tendon::Algorithm::paper, 3);
        const auto r3 = tda3->solve(tau);
        EXPECT_LE(r3.iterations, 3);
        if (r3.status != tendon::SolveStatus::capped) {
          ErrorStats ignored;
          expect_solution<N, S>(*map, lim, tau, r3, ref, vw, what + " cap 3", ignored);
        } else {
          EXPECT_EQ(r3.iterations, 3);
          EXPECT_TRUE(r3.f.maxCoeff() > lim.f_max || r3.f.minCoeff() < lim.f_min) << what;
        }
      }
    }
  }
  const std::string shape = "N=" + std::to_string(N) + (std::is_same<S, float>::value ? " float" : " double");
  for (int a = 0; a < 3; ++a) stats[a].print((shape + " " + tendon::to_string(algorithms[a])).c_str());
}

/// GLPK's simplex on the two-stage LP against the solvers.
template <int N, class S>
void run_glpk_agreement(std::uint64_t salt, int cases) {
  using Tda = tendon::TensionDistribution<N, S>;
  using Tol = Tolerances<S>;
  auto rng = make_rng(salt);
  for (int c = 0; c < cases; ++c) {
    const auto rm = random_map<N, S>(rng, Tol::max_condition);
    const auto map = tendon::TendonMap<N, S>::create(rm.R);
    ASSERT_TRUE(map.has_value());
    const auto lim = draw_limits<N, S>(rng, *map);
    TorqueKind kind{};
    const auto tau = draw_torque<N, S>(rng, *map, lim, kind);
    const Eigen::MatrixXd rd = map->R().template cast<double>();
    const Eigen::VectorXd taud = tau.template cast<double>();
    const RangeAndNull vw = range_and_null(rd, taud);
    GlpkTda lp(rd, vw.w, static_cast<double>(lim.f_min), static_cast<double>(lim.f_max));
    ReferenceSolution ref;
    ref.f.resize(N + 1);
    ASSERT_TRUE(lp.solve(taud.data(), ref.alpha, ref.t, ref.f.data())) << "case " << c;
    ref.ok = true;
    ErrorStats stats;
    for (auto alg : {tendon::Algorithm::exact, tendon::Algorithm::paper, tendon::Algorithm::simplex}) {
      const auto tda = Tda::create(*map, lim, alg, Tda::kMaxUsefulIterations);
      const auto res = tda->solve(tau);
      expect_solution<N, S>(*map, lim, tau, res, ref, vw,
                            std::string("glpk vs ") + tendon::to_string(alg) + " case " + std::to_string(c), stats);
    }
    if (::testing::Test::HasFailure()) return;
  }
}

/// Algorithm 2 transcribed literally from the paper's pseudocode, in long
/// double and in the paper's own variables (v, w; no row scaling), as a
/// reference for the iterates of the library's paper solver. The test of
/// line 3 allows tol [N] for rounding; ties go to the lowest index.
struct PaperIterate {
  double alpha = 1.0, t = 0.0;
  Eigen::VectorXd f;
  int iterations = 0;
  bool violated = false;
};

inline PaperIterate paper_by_the_book(const Eigen::VectorXd& v, const Eigen::VectorXd& w, double f_min, double f_max,
                                      int cap, double tol) {
  using LD = long double;
  const Eigen::Index m = v.size();
  Eigen::Matrix<LD, Eigen::Dynamic, 1> f(m);
  LD alpha = 1;
  LD t = -std::numeric_limits<LD>::infinity();
  for (Eigen::Index i = 0; i < m; ++i) t = std::max(t, (LD(f_min) - LD(v(i))) / LD(w(i)));  // line 1
  const auto update = [&] {
    for (Eigen::Index i = 0; i < m; ++i) f(i) = alpha * LD(v(i)) + t * LD(w(i));
  };
  const auto violated = [&] {
    for (Eigen::Index i = 0; i < m; ++i)
      if (f(i) > LD(f_max) + LD(tol) || f(i) < LD(f_min) - LD(tol)) return true;
    return false;
  };
  update();  // line 2
  int it = 1;
  while (violated() && it < cap) {  // line 3
    Eigen::Index h = 0, l = 0;      // line 4
    for (Eigen::Index i = 1; i < m; ++i) {
      if (f(i) > f(h)) h = i;
      if (f(i) < f(l)) l = i;
    }
    // line 5, Cramer's rule on [v_h w_h; v_l w_l] (alpha, t) = (f_max, f_min)
    const LD det = LD(v(h)) * LD(w(l)) - LD(v(l)) * LD(w(h));
    alpha = (LD(f_max) * LD(w(l)) - LD(f_min) * LD(w(h))) / det;
    t = (LD(v(h)) * LD(f_min) - LD(v(l)) * LD(f_max)) / det;
    update();  // line 6
    ++it;
  }
  PaperIterate out;
  out.alpha = static_cast<double>(alpha);
  out.t = static_cast<double>(t);
  out.f = f.template cast<double>();
  out.iterations = it;
  out.violated = violated();
  return out;
}

/// The library's paper solver follows the transcription iterate by
/// iterate, for caps 1 to 4: same iteration count, same capped/not capped
/// outcome, same f (the clamp of an accepted f is within rounding).
template <int N, class S>
void run_paper_transcription(std::uint64_t salt, int cases) {
  using Tda = tendon::TensionDistribution<N, S>;
  auto rng = make_rng(salt);
  int capped_seen = 0;
  for (int c = 0; c < cases; ++c) {
    const auto rm = random_map<N, S>(rng, Tolerances<S>::max_condition);
    const auto map = tendon::TendonMap<N, S>::create(rm.R);
    ASSERT_TRUE(map.has_value());
    const auto lim = draw_limits<N, S>(rng, *map);
    TorqueKind kind{};
    const auto tau = draw_torque<N, S>(rng, *map, lim, kind);
    const Eigen::VectorXd v = map->pseudo_inverse().template cast<double>() * tau.template cast<double>();
    const Eigen::VectorXd w = map->w().template cast<double>();
    const double fmin = static_cast<double>(lim.f_min);
    const double fmax = static_cast<double>(lim.f_max);
    for (int cap = 1; cap <= 4; ++cap) {
      const auto ref = paper_by_the_book(v, w, fmin, fmax, cap, 1e-9 * fmax);
      const auto tda = Tda::create(*map, lim, tendon::Algorithm::paper, cap);
      ASSERT_TRUE(tda.has_value());
      const auto res = tda->solve(tau);
      const std::string what = "case " + std::to_string(c) + " cap " + std::to_string(cap);
      EXPECT_EQ(res.iterations, ref.iterations) << what;
      EXPECT_EQ(res.status == tendon::SolveStatus::capped, ref.violated) << what;
      if (ref.violated) ++capped_seen;
      // Far-outside iterates carry tensions of up to 1e3 f_max.
      const double scale = std::max(fmax, ref.f.cwiseAbs().maxCoeff());
      EXPECT_LE((res.f.template cast<double>() - ref.f).cwiseAbs().maxCoeff(), 1e-9 * scale) << what;
      EXPECT_NEAR(static_cast<double>(res.alpha), ref.alpha, 1e-9) << what;
      if (::testing::Test::HasFailure()) return;
    }
  }
  // The draw must exercise the cap, or the comparison above proves little.
  EXPECT_GT(capped_seen, 0);
}

/// Section 5.1: with f_min = 0, or with all w_i equal, Algorithm 2
/// terminates by its second iteration (never capped at 2, iterations <= 2).
template <int N, class S>
void run_section_5_1_claims(std::uint64_t salt, int cases) {
  using Tda = tendon::TensionDistribution<N, S>;
  using Map = tendon::TendonMap<N, S>;
  auto rng = make_rng(salt);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 0.006);
  int second_iteration_used = 0;
  for (int c = 0; c < cases; ++c) {
    const bool equal_w = (c % 2) == 1;
    std::optional<Map> map;
    if (equal_w) {
      // R orthogonal to (1, ..., 1): every row sums to zero (section 5.1).
      Eigen::Matrix<double, N, N + 1> r;
      for (int i = 0; i < N; ++i)
        for (int j = 0; j < N + 1; ++j) r(i, j) = g(rng);
      for (int i = 0; i < N; ++i) r.row(i).array() -= r.row(i).mean();
      map = Map::create(r.template cast<S>());
      if (!map) continue;  // a rare rank-deficient draw
    } else {
      map = Map::create(random_map<N, S>(rng, Tolerances<S>::max_condition).R);
    }
    ASSERT_TRUE(map.has_value());
    tendon::TensionLimits<S> lim = draw_limits<N, S>(rng, *map);
    if (!equal_w) lim.f_min = S(0);
    if (!(lim.f_max > lim.f_min)) lim.f_max = S(2) * lim.f_min + S(1);  // (15) with equality is f_max = f_min here
    TorqueKind kind{};
    const auto tau = draw_torque<N, S>(rng, *map, lim, kind);
    const auto tda = Tda::create(*map, lim, tendon::Algorithm::paper, 2);
    ASSERT_TRUE(tda.has_value()) << "f_min " << lim.f_min << " f_max " << lim.f_max;
    const auto res = tda->solve(tau);
    EXPECT_NE(res.status, tendon::SolveStatus::capped)
        << (equal_w ? "equal w" : "f_min = 0") << ", case " << c << ", f " << res.f.transpose();
    EXPECT_LE(res.iterations, 2);
    if (res.iterations == 2) ++second_iteration_used;
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GT(second_iteration_used, cases / 10);  // the claim is about saturated torques: they must occur
}

/// No solve and no create allocates, for any algorithm or input.
template <int N, class S>
void run_no_allocation(std::uint64_t salt) {
  using Tda = tendon::TensionDistribution<N, S>;
  auto rng = make_rng(salt);
  const auto rm = random_map<N, S>(rng, Tolerances<S>::max_condition);
  const auto map = tendon::TendonMap<N, S>::create(rm.R);
  ASSERT_TRUE(map.has_value());
  const tendon::TensionLimits<S> lim{S(2), map->min_f_max(S(2)) * S(3)};
  typename Tda::JointVector taus[4];
  TorqueKind kind{};
  taus[0] = draw_torque<N, S>(rng, *map, lim, kind);
  taus[1] = Tda::JointVector::Constant(S(1e3));
  taus[2] = Tda::JointVector::Zero();
  taus[3] = Tda::JointVector::Constant(std::numeric_limits<S>::quiet_NaN());
  for (auto alg : {tendon::Algorithm::exact, tendon::Algorithm::paper, tendon::Algorithm::simplex}) {
    std::optional<Tda> tda;
    tendon::LimitsStatus ls = tendon::LimitsStatus::not_finite;
    TENDON_EXPECT_NO_ALLOCATION(tda = Tda::create(*map, lim, alg, 3, &ls));
    ASSERT_EQ(ls, tendon::LimitsStatus::ok);
    typename Tda::Result res;
    S sink = 0;
    for (const auto& tau : taus) {
      tendon::SolveStatus st = tendon::SolveStatus::ok;
      TENDON_EXPECT_NO_ALLOCATION(st = tda->solve(tau, res));
      TENDON_EXPECT_NO_ALLOCATION(sink += tda->solve(tau).alpha);
      EXPECT_EQ(st, res.status);
    }
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace tendon_test
