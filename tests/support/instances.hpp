#pragma once
// The N = 3 shapes (the R2 finger) of every class template of the core, in
// float and double, are instantiated once, in instances.cpp, for every test
// binary that links it (tests/CMakeLists.txt: tendon_test_instances).
// Including this header suppresses their implicit instantiation in a test
// file: unoptimized (sanitizer) builds then compile none of their members
// there. (An optimizing build still instantiates what it inlines.)

#include <tendon/tendon.hpp>

#define TENDON_TEST_INSTANCES(prefix)                                         \
  prefix template class tendon::TendonMap<3, float>;                          \
  prefix template class tendon::TendonMap<3, double>;                         \
  prefix template class tendon::TensionDistribution<3, float>;                \
  prefix template class tendon::TensionDistribution<3, double>;               \
  prefix template class tendon::Controller<tendon::JointSpaceLaw<3, float>>;  \
  prefix template class tendon::Controller<tendon::JointSpaceLaw<3, double>>; \
  prefix template class tendon::Controller<tendon::TendonSpaceLaw<3, float>>; \
  prefix template class tendon::Controller<tendon::TendonSpaceLaw<3, double>>;

#if !defined(TENDON_TEST_INSTANCES_DEFINITION)
TENDON_TEST_INSTANCES(extern)
#endif
