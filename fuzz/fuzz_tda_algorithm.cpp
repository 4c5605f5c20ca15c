// The algorithm of one fuzz_tda harness: fuzz_tda.cpp is compiled once and
// linked with this file, built with TENDON_FUZZ_ALGORITHM = exact | paper |
// simplex.
#include <tendon/tda_types.hpp>

#ifndef TENDON_FUZZ_ALGORITHM
#error "define TENDON_FUZZ_ALGORITHM as exact, paper or simplex"
#endif

namespace tendon_fuzz {
extern const tendon::Algorithm kTdaAlgorithm;
const tendon::Algorithm kTdaAlgorithm = tendon::Algorithm::TENDON_FUZZ_ALGORITHM;
}  // namespace tendon_fuzz
