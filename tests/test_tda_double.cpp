// Randomized properties of TensionDistribution in double, N = 1..6: the exact,
// paper and simplex solvers against a brute-force vertex reference and
// GLPK's simplex, and no allocation.
#include <tendon/tension_distribution.hpp>

#include "tda_properties.hpp"

// Every member of every shape compiles.
template class tendon::TensionDistribution<1, double>;
template class tendon::TensionDistribution<2, double>;
template class tendon::TensionDistribution<3, double>;
template class tendon::TensionDistribution<4, double>;
template class tendon::TensionDistribution<5, double>;
template class tendon::TensionDistribution<6, double>;
template struct tendon::TdaResult<3, double>;
template struct tendon::TensionLimits<double>;

namespace {

using tendon_test::Shape;
using Shapes = ::testing::Types<Shape<1, double>, Shape<2, double>, Shape<3, double>, Shape<4, double>, Shape<5, double>, Shape<6, double>>;

template <class T>
class TdaRandom : public ::testing::Test {};
TYPED_TEST_SUITE(TdaRandom, Shapes);

// The reference costs far more than the solvers: a quarter of the default
// case count per shape keeps the binary fast (raise with --tendon-cases).
TYPED_TEST(TdaRandom, AllAlgorithmsMatchTheVertexReference) {
  tendon_test::run_random_agreement<TypeParam::n, typename TypeParam::scalar>(
      7000 + 0 + TypeParam::n, std::max(1, tendon_test::random_cases() / 4));
}

TYPED_TEST(TdaRandom, AllAlgorithmsMatchGlpk) {
  tendon_test::run_glpk_agreement<TypeParam::n, typename TypeParam::scalar>(
      7100 + TypeParam::n, std::max(1, tendon_test::random_cases() / 20));
}

TYPED_TEST(TdaRandom, PaperSolverFollowsTheTranscribedAlgorithm2) {
  tendon_test::run_paper_transcription<TypeParam::n, typename TypeParam::scalar>(
      7300 + TypeParam::n, std::max(1, tendon_test::random_cases() / 4));
}

TYPED_TEST(TdaRandom, PaperTerminatesBySecondIterationWhenFminIsZeroOrWIsEqual) {
  tendon_test::run_section_5_1_claims<TypeParam::n, typename TypeParam::scalar>(
      7400 + TypeParam::n, tendon_test::random_cases());
}

TYPED_TEST(TdaRandom, SolveAndCreateDoNotAllocate) {
  tendon_test::run_no_allocation<TypeParam::n, typename TypeParam::scalar>(7200 + 0 + TypeParam::n);
}

}  // namespace
