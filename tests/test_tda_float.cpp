// Randomized properties of TensionDistribution in float, N = 1..6: the exact,
// paper and simplex solvers against a brute-force vertex reference, and no allocation.
#include <tendon/tension_distribution.hpp>

#include "tda_properties.hpp"

// Every member of every shape compiles.
template class tendon::TensionDistribution<1, float>;
template class tendon::TensionDistribution<2, float>;
template class tendon::TensionDistribution<3, float>;
template class tendon::TensionDistribution<4, float>;
template class tendon::TensionDistribution<5, float>;
template class tendon::TensionDistribution<6, float>;
template struct tendon::TdaResult<3, float>;
template struct tendon::TensionLimits<float>;

namespace {

using tendon_test::Shape;
using Shapes = ::testing::Types<Shape<1, float>, Shape<2, float>, Shape<3, float>, Shape<4, float>, Shape<5, float>, Shape<6, float>>;

template <class T>
class TdaRandom : public ::testing::Test {};
TYPED_TEST_SUITE(TdaRandom, Shapes);

// The reference costs far more than the solvers: a quarter of the default
// case count per shape keeps the binary fast (raise with --tendon-cases).
TYPED_TEST(TdaRandom, AllAlgorithmsMatchTheVertexReference) {
  tendon_test::run_random_agreement<TypeParam::n, typename TypeParam::scalar>(
      7000 + 50 + TypeParam::n, std::max(1, tendon_test::random_cases() / 4));
}

TYPED_TEST(TdaRandom, PaperTerminatesBySecondIterationWhenFminIsZeroOrWIsEqual) {
  tendon_test::run_section_5_1_claims<TypeParam::n, typename TypeParam::scalar>(
      7450 + TypeParam::n, tendon_test::random_cases());
}

TYPED_TEST(TdaRandom, SolveAndCreateDoNotAllocate) {
  tendon_test::run_no_allocation<TypeParam::n, typename TypeParam::scalar>(7200 + 50 + TypeParam::n);
}

}  // namespace
