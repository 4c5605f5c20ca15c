#pragma once
// Heap-allocation probe for the tests.
//
// Two independent mechanisms, because each misses something on its own:
//  - every test binary is linked with -Wl,--wrap=malloc (and calloc,
//    realloc), so each call from project or Eigen code reaches a counter
//    here; operator new of libstdc++ calls malloc and is counted too;
//  - EIGEN_RUNTIME_NO_MALLOC is defined for every test target and
//    ExpectNoAllocation switches Eigen's own check off and on, so an
//    allocation inside Eigen asserts at its source.

#include <cstddef>
#include <Eigen/Core>
#include <gtest/gtest.h>

namespace tendon_test {

/// Number of malloc/calloc/realloc calls made by this process so far.
std::size_t allocation_count() noexcept;

/// Counts the allocations made while it lives.
class AllocationProbe {
 public:
  AllocationProbe() noexcept : start_(allocation_count()) {}
  std::size_t allocations() const noexcept { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace tendon_test

/// Runs statement with Eigen's malloc check armed and fails the test if any
/// heap allocation happened meanwhile.
#define TENDON_EXPECT_NO_ALLOCATION(statement)                                 \
  do {                                                                         \
    ::tendon_test::AllocationProbe tendon_probe_;                              \
    ::Eigen::internal::set_is_malloc_allowed(false);                           \
    statement;                                                                 \
    ::Eigen::internal::set_is_malloc_allowed(true);                            \
    EXPECT_EQ(tendon_probe_.allocations(), 0u) << "allocated in: " #statement; \
  } while (false)
