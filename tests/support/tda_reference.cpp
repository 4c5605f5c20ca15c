// The references of tda_reference.hpp, compiled once for every test binary
// that uses them (TENDON_TEST_COMPILED_SUPPORT).
#include "tda_reference.hpp"
#include "tda_reference_impl.hpp"
