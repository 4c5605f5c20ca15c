// Randomized properties of TensionDistribution, one typed suite over
// N = 1..6 in double and float (TdaRandom): the exact, paper and simplex
// solvers against a brute-force vertex reference, the termination claims
// of section 5.1, and no allocation; and the two double properties over the
// double shapes (TdaRandomDouble): GLPK's simplex, and the paper solver
// against the transcribed Algorithm 2. The bodies are in tda_shapes.cpp,
// compiled once per N (tda_properties.hpp).
#include <algorithm>
#include <cstdint>
#include <type_traits>

#include <gtest/gtest.h>

#include "test_shapes.hpp"  // generated: TENDON_TEST_SHAPES_OF
#include "random.hpp"
#include "tda_properties.hpp"

namespace {

template <int N, class Scalar>
struct Shape {
  static constexpr int n = N;
  using scalar = Scalar;
  static constexpr bool is_float = std::is_same<Scalar, float>::value;
  /// Each shape draws its own stream: salt base + N, + 50 in float.
  static constexpr std::uint64_t salt(std::uint64_t base) { return base + (is_float ? 50 : 0) + N; }
};

template <class T>
class TdaRandom : public ::testing::Test {};

using Shapes = ::testing::Types<TENDON_TEST_SHAPES_OF(double), TENDON_TEST_SHAPES_OF(float)>;
TYPED_TEST_SUITE(TdaRandom, Shapes);

// The reference costs far more than the solvers: a quarter of the default
// case count per shape keeps the binary fast (raise with --tendon-cases).
TYPED_TEST(TdaRandom, AllAlgorithmsMatchTheVertexReference) {
  tendon_test::run_random_agreement<TypeParam::n, typename TypeParam::scalar>(
      TypeParam::salt(7000), std::max(1, tendon_test::random_cases() / 4));
}

TYPED_TEST(TdaRandom, PaperTerminatesBySecondIterationWhenFminIsZeroOrWIsEqual) {
  tendon_test::run_section_5_1_claims<TypeParam::n, typename TypeParam::scalar>(TypeParam::salt(7400),
                                                                                tendon_test::random_cases());
}

TYPED_TEST(TdaRandom, SolveAndCreateDoNotAllocate) {
  tendon_test::run_no_allocation<TypeParam::n, typename TypeParam::scalar>(TypeParam::salt(7200));
}

// The double-only properties run over the double shapes alone.
template <class T>
class TdaRandomDouble : public ::testing::Test {};
using DoubleShapes = ::testing::Types<TENDON_TEST_SHAPES_OF(double)>;
TYPED_TEST_SUITE(TdaRandomDouble, DoubleShapes);

// GLPK solves in double: its answer is a reference for the double solvers.
// (The float solvers meet the double vertex reference above; on the float
// maps, rounded from double, GLPK's own simplex reports failure for some
// draws of N = 6.)
TYPED_TEST(TdaRandomDouble, AllAlgorithmsMatchGlpk) {
  tendon_test::run_glpk_agreement<TypeParam::n, typename TypeParam::scalar>(
      TypeParam::salt(7100), std::max(1, tendon_test::random_cases() / 20));
}

// The transcription's iterates are compared to 1e-9 of f_max: a double
// property (a float solver's iterates carry float rounding).
TYPED_TEST(TdaRandomDouble, PaperSolverFollowsTheTranscribedAlgorithm2) {
  tendon_test::run_paper_transcription<TypeParam::n, typename TypeParam::scalar>(
      TypeParam::salt(7300), std::max(1, tendon_test::random_cases() / 4));
}

}  // namespace
