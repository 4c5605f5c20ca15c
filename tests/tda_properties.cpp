// The shape-free half of the TDA properties (tda_properties.hpp): drawing
// torques, the checks against the references and the transcription of
// Algorithm 2, in double with dynamic-size matrices, compiled once.
#include "tda_properties.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include <gtest/gtest.h>

namespace tendon_test {

Eigen::VectorXd draw_torque(std::mt19937_64& rng, const Eigen::MatrixXd& r, double f_min, double f_max,
                            TorqueKind& kind) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Index n = r.rows();
  const double k = u01(rng);
  Eigen::VectorXd f(n + 1);
  for (Eigen::Index i = 0; i < n + 1; ++i) f(i) = f_min + (f_max - f_min) * (0.02 + 0.96 * u01(rng));
  if (k < 0.3) {
    kind = TorqueKind::feasible;
    return r * f;
  }
  if (k < 0.6) {
    kind = TorqueKind::outside;
    return r * f * (1.0 + 2.0 * u01(rng));
  }
  if (k < 0.93) {
    kind = TorqueKind::far_outside;
    Eigen::VectorXd d(n);
    for (Eigen::Index i = 0; i < n; ++i) d(i) = g(rng);
    const double strength = r.cwiseAbs().maxCoeff() * f_max;
    return d.normalized() * strength * std::pow(10.0, 3.0 * u01(rng));
  }
  kind = TorqueKind::special;
  const int which = static_cast<int>(u01(rng) * 3.0);
  if (which == 0) return Eigen::VectorXd::Zero(n);
  if (which == 1) {
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
    // (The value is drawn before the index: the right operand of = is
    // sequenced first.)
    tau(static_cast<Eigen::Index>(u01(rng) * static_cast<double>(n)) % n) = (u01(rng) - 0.5) * 20.0;
    return tau;
  }
  return r * f * 1e-9;
}

void ErrorStats::print(const char* what) const {
  if (std::getenv("TENDON_TDA_VERBOSE") == nullptr) return;
  std::printf(
      "%s: %ld cases (%ld scaled): max |d alpha| %.3g, max |d f|/f_max %.3g, max |d t|/f_max %.3g, "
      "max torque residual %.3g\n",
      what, cases, scaled, alpha, f, t, torque);
}

void expect_solution(const Eigen::MatrixXd& r, double f_min, double f_max, const Eigen::VectorXd& tau,
                     const SolveView& res, const ReferenceSolution& ref, const RangeAndNull& vw,
                     const std::string& what, const Tolerance& tol, ErrorStats& stats) {
  const Eigen::VectorXd& f = res.f;
  const double alpha = res.alpha;
  ASSERT_TRUE(res.status == tendon::SolveStatus::ok || res.status == tendon::SolveStatus::scaled)
      << what << ": status " << tendon::to_string(res.status);
  // Bounds hold exactly (the solvers clamp after a verified solve).
  EXPECT_GE(f.minCoeff(), f_min) << what;
  EXPECT_LE(f.maxCoeff(), f_max) << what;
  EXPECT_GE(alpha, 0.0) << what;
  EXPECT_LE(alpha, 1.0) << what;
  // The status is solve()'s return value alone; it agrees with the result.
  EXPECT_EQ(res.status == tendon::SolveStatus::ok, alpha == 1.0) << what;
  // R f = alpha tau*.
  const double torque_err = (r * f - alpha * tau).cwiseAbs().maxCoeff();
  const double torque_scale = r.cwiseAbs().maxCoeff() * f_max;
  EXPECT_LE(torque_err, tol.torque_rel * torque_scale) << what;
  // The reference optimum.
  const double da = std::abs(alpha - ref.alpha);
  const double df = (f - ref.f).cwiseAbs().maxCoeff() / f_max;
  const double dt = std::abs(res.t - ref.t) / f_max;
  EXPECT_LE(da, tol.alpha) << what << ": alpha " << alpha << " vs " << ref.alpha;
  EXPECT_LE(df, tol.f_rel) << what << ": f " << f.transpose() << " vs " << ref.f.transpose();
  EXPECT_LE(dt, tol.f_rel) << what << ": t " << res.t << " vs " << ref.t;
  // t least: some tendon is at f_min (else t could be lowered).
  EXPECT_LE(f.minCoeff() - f_min, tol.f_rel * f_max) << what;
  // alpha greatest: a slightly larger scale is infeasible (L > U).
  if (alpha < 1.0 - 1e3 * tol.alpha) {
    const double bumped = alpha + 1e2 * tol.alpha;
    const auto lu = t_interval(vw, bumped, f_min, f_max);
    EXPECT_GT(lu.first, lu.second) << what << ": alpha " << alpha << " is not the greatest";
  }
  stats.alpha = std::max(stats.alpha, da);
  stats.f = std::max(stats.f, df);
  stats.t = std::max(stats.t, dt);
  stats.torque = std::max(stats.torque, torque_err / torque_scale);
}

PaperIterate paper_by_the_book(const Eigen::VectorXd& v, const Eigen::VectorXd& w, double f_min, double f_max, int cap,
                               double tol) {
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
  out.f = f.cast<double>();
  out.iterations = it;
  out.violated = violated();
  return out;
}

}  // namespace tendon_test
