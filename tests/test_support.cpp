// The allocation probe itself must be able to fail: a deliberate allocation
// trips both mechanisms.
#include <cstdlib>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "alloc_probe.hpp"

TEST(AllocationProbe, CountsADeliberateMalloc) {
  tendon_test::AllocationProbe probe;
  void* volatile p = std::malloc(64);
  std::free(p);
  EXPECT_EQ(probe.allocations(), 1u);
}

// A volatile global keeps the compiler from eliding the new/delete pair.
std::vector<double>* volatile g_sink = nullptr;

TEST(AllocationProbe, CountsOperatorNewThroughMalloc) {
  tendon_test::AllocationProbe probe;
  g_sink = new std::vector<double>(100);
  delete g_sink;
  EXPECT_GE(probe.allocations(), 2u);
}

TEST(AllocationProbe, CountsAnEigenDynamicMatrix) {
  tendon_test::AllocationProbe probe;
  Eigen::MatrixXd m = Eigen::MatrixXd::Random(8, 8);
  EXPECT_GT(m.norm(), 0.0);
  EXPECT_GE(probe.allocations(), 1u);
}

TEST(AllocationProbeDeathTest, EigenCheckIsArmed) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXd m(16, 16);
        m.setZero();
      },
      "");
}

TEST(AllocationProbe, FixedSizeEigenDoesNotAllocate) {
  TENDON_EXPECT_NO_ALLOCATION({
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    volatile double d = m.trace();
    (void)d;
  });
}
