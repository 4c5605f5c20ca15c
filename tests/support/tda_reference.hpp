#pragma once
// Independent references for Problem 1 (tension distribution), in double
// with dynamic-size Eigen (the same code for every N):
//  - reference_by_vertices: brute force over the vertices of the feasible
//    polygon in the (alpha, t) plane;
//  - GlpkTda: the two-stage LP of Problem 1 through GLPK's simplex.
// Neither shares code or formulas with the library: v and w come from an
// SVD of R, and the polygon is built from the raw constraints (13)-(16).
//
// The free functions (an SVD and the vertex search, the costly part to
// compile) are inline here unless TENDON_TEST_COMPILED_SUPPORT is defined,
// as it is for the test binaries: there they are compiled once, in
// tda_reference.cpp.

#include <utility>
#include <vector>

#include <Eigen/Core>
#include <glpk.h>

#if defined(TENDON_TEST_COMPILED_SUPPORT)
#define TENDON_TEST_INLINE
#else
#define TENDON_TEST_INLINE inline
#endif

namespace tendon_test {

struct ReferenceSolution {
  double alpha = 0.0;  // greatest torque scale
  double t = 0.0;      // least internal tension at that scale [N]
  Eigen::VectorXd f;   // tensions [N]
  bool ok = false;
};

/// v = R^+ tau* and the null vector w of R, both by SVD.
struct RangeAndNull {
  Eigen::VectorXd v;
  Eigen::VectorXd w;
};

/// v = R^+ tau (minimum norm, by SVD) and w (unit, positive null vector of R, by SVD).
TENDON_TEST_INLINE RangeAndNull range_and_null(const Eigen::MatrixXd& r, const Eigen::VectorXd& tau);

/// Brute force: every vertex of the polygon
///   { (alpha, t) : 0 <= alpha <= 1, f_min <= alpha v_i + t w_i <= f_max }
/// is the intersection of two of its 2m + 2 boundary lines. The feasible
/// vertex of greatest alpha, and among those of (numerically) equal alpha
/// the least t, is the optimum of both stages of Problem 1 (an LP attains its
/// optimum at a vertex, and the polygon is bounded because w > 0).
/// feas_tol [N] is the slack allowed when testing a computed vertex.
TENDON_TEST_INLINE ReferenceSolution reference_by_vertices(const Eigen::MatrixXd& r, const Eigen::VectorXd& tau,
                                                           double f_min, double f_max, double feas_tol = 1e-9);

/// The lower and upper bounds on t at a given alpha, L(alpha) and U(alpha),
/// from the raw constraints: alpha is feasible iff L <= U.
TENDON_TEST_INLINE std::pair<double, double> t_interval(const RangeAndNull& vw, double alpha, double f_min,
                                                        double f_max);

/// Problem 1 as a two-stage LP in GLPK (double-precision primal simplex),
/// over x = (f_1..f_m, alpha):
///   stage 1: maximize alpha s.t. R f - alpha tau* = 0, f_min <= f <= f_max, 0 <= alpha <= 1;
///   stage 2 (if alpha = 1): fix alpha = 1, minimize W f.
/// One problem object is kept and reused: a solve replaces only the alpha
/// column (-tau*), the objective and the bounds of alpha, and GLPK starts
/// from the previous basis.
class GlpkTda {
 public:
  GlpkTda(const Eigen::MatrixXd& r, const Eigen::VectorXd& w, double f_min, double f_max)
      : n_(static_cast<int>(r.rows())), m_(static_cast<int>(r.cols())), w_(w) {
    glp_term_out(GLP_OFF);  // glp_adv_basis prints even with msg_lev off
    lp_ = glp_create_prob();
    glp_set_obj_dir(lp_, GLP_MAX);
    glp_add_rows(lp_, n_);
    glp_add_cols(lp_, m_ + 1);
    for (int i = 1; i <= n_; ++i) glp_set_row_bnds(lp_, i, GLP_FX, 0.0, 0.0);
    for (int j = 1; j <= m_; ++j) glp_set_col_bnds(lp_, j, GLP_DB, f_min, f_max);
    glp_set_col_bnds(lp_, m_ + 1, GLP_DB, 0.0, 1.0);
    std::vector<int> ind(static_cast<std::size_t>(n_) + 1);
    std::vector<double> val(static_cast<std::size_t>(n_) + 1);
    for (int j = 1; j <= m_; ++j) {
      int len = 0;
      for (int i = 1; i <= n_; ++i) {
        const double rij = r(i - 1, j - 1);
        if (rij == 0.0) continue;
        ++len;
        ind[static_cast<std::size_t>(len)] = i;
        val[static_cast<std::size_t>(len)] = rij;
      }
      glp_set_mat_col(lp_, j, len, ind.data(), val.data());
    }
    glp_init_smcp(&parm_);
    parm_.msg_lev = GLP_MSG_OFF;
    parm_.presolve = GLP_OFF;
    ind_.resize(static_cast<std::size_t>(n_) + 1);
    val_.resize(static_cast<std::size_t>(n_) + 1);
    glp_adv_basis(lp_, 0);
  }
  GlpkTda(const GlpkTda&) = delete;
  GlpkTda& operator=(const GlpkTda&) = delete;
  ~GlpkTda() { glp_delete_prob(lp_); }

  /// The simplex parameters (message level off, presolver off by default).
  glp_smcp& params() { return parm_; }

  /// Solves for tau* (n values); writes alpha, t = W f and f (m values).
  /// Returns false if GLPK reports a failure.
  bool solve(const double* tau, double& alpha, double& t, double* f) {
    int len = 0;
    for (int i = 1; i <= n_; ++i) {
      const double v = -tau[i - 1];
      if (v == 0.0) continue;
      ++len;
      ind_[static_cast<std::size_t>(len)] = i;
      val_[static_cast<std::size_t>(len)] = v;
    }
    glp_set_mat_col(lp_, m_ + 1, len, ind_.data(), val_.data());
    // Stage 1: maximize alpha.
    glp_set_obj_dir(lp_, GLP_MAX);
    for (int j = 1; j <= m_; ++j) glp_set_obj_coef(lp_, j, 0.0);
    glp_set_obj_coef(lp_, m_ + 1, 1.0);
    if (!run()) return false;
    alpha = glp_get_col_prim(lp_, m_ + 1);
    if (alpha >= 1.0 - 1e-12) {
      // Stage 2: alpha = 1, minimize t = W f.
      glp_set_col_bnds(lp_, m_ + 1, GLP_FX, 1.0, 1.0);
      glp_set_obj_dir(lp_, GLP_MIN);
      glp_set_obj_coef(lp_, m_ + 1, 0.0);
      for (int j = 1; j <= m_; ++j) glp_set_obj_coef(lp_, j, w_(j - 1));
      const bool ok = run();
      glp_set_col_bnds(lp_, m_ + 1, GLP_DB, 0.0, 1.0);
      if (!ok) return false;
      alpha = 1.0;
    }
    t = 0.0;
    for (int j = 1; j <= m_; ++j) {
      f[j - 1] = glp_get_col_prim(lp_, j);
      t += w_(j - 1) * f[j - 1];
    }
    return true;
  }

 private:
  bool run() {
    if (glp_simplex(lp_, &parm_) != 0) {
      // A stale basis can be singular after the column changed: restart.
      glp_adv_basis(lp_, 0);
      if (glp_simplex(lp_, &parm_) != 0) return false;
    }
    return glp_get_status(lp_) == GLP_OPT;
  }

  glp_prob* lp_ = nullptr;
  glp_smcp parm_{};
  int n_;
  int m_;
  Eigen::VectorXd w_;
  std::vector<int> ind_;
  std::vector<double> val_;
};

}  // namespace tendon_test

#if !defined(TENDON_TEST_COMPILED_SUPPORT)
#include "tda_reference_impl.hpp"
#endif
