#include "rt/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace {

// Escapes a pointer so that the compiler cannot elide the allocation (allowed since C++14).
void* volatile g_sink = nullptr;

void allocateOnce() {
  int* p = new int(42);
  g_sink = p;
  delete static_cast<int*>(g_sink);
}

TEST(AllocationCounter, CountsADeliberateAllocationOnTheCallingThread) {
  rt::AllocationScope scope;
  allocateOnce();
  EXPECT_EQ(scope.count(), 1u);
}

TEST(AllocationCounter, IgnoresAllocationsOfOtherThreads) {
  std::uint64_t other = 0;
  std::uint64_t total_during = 0;
  std::thread worker;
  {
    rt::AllocationScope scope;
    const std::uint64_t total_before = rt::totalAllocations();
    worker = std::thread([&other] {
      rt::AllocationScope inner;
      allocateOnce();
      allocateOnce();
      other = inner.count();
    });
    const std::uint64_t after_spawn = scope.count();  // std::thread itself allocates here
    worker.join();
    EXPECT_EQ(scope.count(), after_spawn);
    total_during = rt::totalAllocations() - total_before;
  }
  EXPECT_EQ(other, 2u);
  EXPECT_GE(total_during, 2u);
}

}  // namespace
