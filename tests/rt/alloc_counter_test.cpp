#include "rt/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <thread>

namespace {

TEST(AllocationCounter, CountsADeliberateAllocationOnTheCallingThread) {
  rt::AllocationScope scope;
  auto p = std::make_unique<int>(42);
  EXPECT_EQ(*p, 42);
  EXPECT_EQ(scope.count(), 1u);
}

TEST(AllocationCounter, IgnoresAllocationsOfOtherThreads) {
  rt::AllocationScope scope;
  const std::uint64_t total_before = rt::totalAllocations();
  std::uint64_t other = 0;
  std::thread worker([&other] {
    rt::AllocationScope inner;
    auto p = std::make_unique<double[]>(16);
    p[0] = 1.0;
    other = inner.count();
  });
  const std::uint64_t after_spawn = scope.count();  // std::thread itself may allocate here
  worker.join();
  EXPECT_EQ(other, 1u);
  EXPECT_EQ(scope.count(), after_spawn);
  EXPECT_GE(rt::totalAllocations() - total_before, 1u);
}

}  // namespace
