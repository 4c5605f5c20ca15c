// Explicit instantiation of every class template of the core for N = 3 in
// float and double (instances.hpp), so that every member compiles, not only
// those a test calls, and is compiled once for the test binaries.
// (The other shapes, N = 1..6, are instantiated in tests/map_shapes.cpp and
// tests/tda_shapes.cpp, one object per N.)
#define TENDON_TEST_INSTANCES_DEFINITION
#include "instances.hpp"

TENDON_TEST_INSTANCES()

template struct tendon::JointSpaceLaw<3, float>;
template struct tendon::JointSpaceLaw<3, double>;
template struct tendon::TendonSpaceLaw<3, float>;
template struct tendon::TendonSpaceLaw<3, double>;
template struct tendon::TdaResult<3, float>;
template struct tendon::TdaResult<3, double>;
