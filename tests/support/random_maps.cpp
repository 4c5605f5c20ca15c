// random_map() for every shape the tests draw, compiled once
// (TENDON_TEST_COMPILED_SUPPORT; random_maps.hpp declares them extern).
#include "random_maps.hpp"

namespace tendon_test {

#define TENDON_TEST_RANDOM_MAP(N, S) template RandomMap<N, S> random_map<N, S>(std::mt19937_64&, double, double);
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

}  // namespace tendon_test
