#pragma once
// Test helper: run a callable with Eigen's heap forbidden and count the thread's allocations.

#include <Eigen/Core>
#include <cstdint>

#include "rt/alloc_counter.hpp"

namespace test_support {

/// Runs f() with Eigen's run-time malloc check armed (an Eigen heap allocation asserts) and
/// returns how many heap allocations the calling thread made inside f().
template <class F>
std::uint64_t allocationsDuring(F&& f) {
  rt::AllocationScope scope;
  Eigen::internal::set_is_malloc_allowed(false);
  f();
  Eigen::internal::set_is_malloc_allowed(true);
  return scope.count();
}

}  // namespace test_support
