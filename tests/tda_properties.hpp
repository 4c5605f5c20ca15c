#pragma once
// Randomized properties of TensionDistribution, run by the typed suite
// TdaRandom of test_tda_random.cpp over N = 1..6 in float and double: every
// algorithm against the brute-force vertex reference and GLPK, on random
// maps with random limits and torques inside and far outside the feasible
// set; the paper solver against a transcription of Algorithm 2; the
// termination claims of section 5.1; no allocation.
//
// Where the time goes: a shape's code is the library's map and tension
// distribution for that shape and the calls a property makes on them;
// drawing torques, the references and the comparisons, all in double
// anyway, take dynamic-size matrices and are the same code for every
// shape. So the per-shape half (tda_shapes.cpp) is compiled once per N,
// each object holding both scalars, and the shape-free half
// (tda_properties.cpp) once for all: no translation unit instantiates
// every shape.

#include <cstdint>
#include <random>
#include <string>

#include <Eigen/Core>
#include <tendon/status.hpp>

#include "tda_reference.hpp"

namespace tendon_test {

// ---------------------------------------------------------------- per shape (tda_shapes.cpp)

/// Every algorithm against the vertex reference on random cases.
template <int N, class S>
void run_random_agreement(std::uint64_t salt, int cases);
/// GLPK's simplex on the two-stage LP against the solvers.
template <int N, class S>
void run_glpk_agreement(std::uint64_t salt, int cases);
/// The library's paper solver follows the transcription iterate by
/// iterate, for caps 1 to 4: same iteration count, same capped/not capped
/// outcome, same f (the clamp of an accepted f is within rounding).
template <int N, class S>
void run_paper_transcription(std::uint64_t salt, int cases);
/// Section 5.1: with f_min = 0, or with all w_i equal, Algorithm 2
/// terminates by its second iteration (never capped at 2, iterations <= 2).
template <int N, class S>
void run_section_5_1_claims(std::uint64_t salt, int cases);
/// No solve and no create allocates, for any algorithm or input.
template <int N, class S>
void run_no_allocation(std::uint64_t salt);

// ---------------------------------------------------------------- shape-free (tda_properties.cpp)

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
struct Tolerance {
  double alpha;
  double f_rel;          // of f_max
  double torque_rel;     // of |R| f_max
  double ref_feas_rel;   // vertex test slack, of f_max
  double max_condition;  // of the random maps
};
template <class Scalar>
struct Tolerances;
template <>
struct Tolerances<double> {
  static constexpr Tolerance value{1e-9, 1e-7, 1e-10, 1e-11, 30.0};
};
template <>
struct Tolerances<float> {
  static constexpr Tolerance value{2e-3, 2e-3, 1e-5, 1e-5, 10.0};
};

enum class TorqueKind { feasible, outside, far_outside, special };

/// Random torques [N·m] for a map R (in double): R f for f in the box
/// (feasible, alpha = 1), that times U(1, 3) (just outside), a Gaussian
/// direction of 1 to 1000 times the finger's strength (far outside), and
/// specials (zero, one joint, tiny).
Eigen::VectorXd draw_torque(std::mt19937_64& rng, const Eigen::MatrixXd& r, double f_min, double f_max,
                            TorqueKind& kind);

/// Largest errors seen, for the report printed when TENDON_TDA_VERBOSE is set.
struct ErrorStats {
  double alpha = 0, f = 0, t = 0, torque = 0;
  long cases = 0, scaled = 0;
  void print(const char* what) const;
};

/// One solve, in double (every value of float or double converts exactly).
struct SolveView {
  tendon::SolveStatus status = tendon::SolveStatus::invalid_input;
  Eigen::VectorXd f;
  double alpha = 0.0;
  double t = 0.0;
  int iterations = 0;
};

/// Checks one solution of a map r, limits [f_min, f_max] and torque tau
/// against the reference and the invariants of Problem 1; stops at the
/// first fatal failure.
void expect_solution(const Eigen::MatrixXd& r, double f_min, double f_max, const Eigen::VectorXd& tau,
                     const SolveView& res, const ReferenceSolution& ref, const RangeAndNull& vw,
                     const std::string& what, const Tolerance& tol, ErrorStats& stats);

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
PaperIterate paper_by_the_book(const Eigen::VectorXd& v, const Eigen::VectorXd& w, double f_min, double f_max, int cap,
                               double tol);

}  // namespace tendon_test
