// GoogleTest main that also takes the project's own flags:
//   --tendon-cases=N  cases per randomized property
//   --tendon-seed=S   base seed of the randomized properties
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "random.hpp"

namespace {
int g_cases = 2000;
std::uint64_t g_seed = 20130101;
}  // namespace

namespace tendon_test {
int random_cases() noexcept { return g_cases; }
std::uint64_t random_seed() noexcept { return g_seed; }
}  // namespace tendon_test

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--tendon-cases=", 0) == 0) {
      g_cases = std::atoi(arg.c_str() + std::strlen("--tendon-cases="));
    } else if (arg.rfind("--tendon-seed=", 0) == 0) {
      g_seed = std::strtoull(arg.c_str() + std::strlen("--tendon-seed="), nullptr, 10);
    } else {
      std::fprintf(stderr, "unknown argument: %s\n", argv[i]);
      return 2;
    }
  }
  if (g_cases < 1) g_cases = 1;
  return RUN_ALL_TESTS();
}
