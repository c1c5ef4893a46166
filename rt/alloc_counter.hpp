#pragma once
// Heap allocation counter: the program's operator new/delete are replaced (alloc_counter.cpp)
// to count allocations per thread and in total, so that tests and the firmware can prove that a
// thread allocated nothing after initialisation.

#include <cstdint>

namespace rt {

/// Allocations made so far by the calling thread.
std::uint64_t threadAllocations() noexcept;

/// Allocations made so far by all threads.
std::uint64_t totalAllocations() noexcept;

/// Counts the calling thread's allocations from construction on.
class AllocationScope {
 public:
  AllocationScope() noexcept : start_(threadAllocations()) {}
  [[nodiscard]] std::uint64_t count() const noexcept { return threadAllocations() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace rt
