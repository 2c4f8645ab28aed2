#pragma once
// Counts heap allocations in a scope. alloc_counter.cpp replaces the global operator new/delete and
// the C allocation functions (malloc, calloc, realloc, aligned_alloc, posix_memalign: Eigen uses
// malloc directly) of the test_qp executable. Not with AddressSanitizer, which owns them:
// AllocationCountingSupported() is then false and the tests that need it skip.

#include <cstddef>

namespace rigmpc::testing {

bool AllocationCountingSupported() noexcept;
/// Allocations made since the process started.
std::size_t GlobalAllocationCount() noexcept;

class AllocationCounter {
 public:
  AllocationCounter() noexcept : start_(GlobalAllocationCount()) {}
  std::size_t count() const noexcept { return GlobalAllocationCount() - start_; }

 private:
  std::size_t start_;
};

}  // namespace rigmpc::testing
