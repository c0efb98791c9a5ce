// Counts heap allocations made by the calling thread, to prove in tests that a per-step
// path (update, solve, controller step) allocates nothing. Link hoclbf_test_support
// (hoclbf_add_test does), which wraps glibc's malloc family — so operator new and Eigen's
// own aligned mallocs are both counted.
//
//   hoclbf::testing::AllocationCounter counter;   // starts counting at construction
//   solver.solve();
//   EXPECT_EQ(counter.count(), 0u);
#pragma once

#include <cstddef>

namespace hoclbf::testing {

/// Number of allocations this thread made since it started.
std::size_t thread_allocation_count() noexcept;

class AllocationCounter {
 public:
  AllocationCounter() noexcept : start_(thread_allocation_count()) {}
  std::size_t count() const noexcept { return thread_allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace hoclbf::testing
