#pragma once
// Counts the heap allocations of the calling thread, so that a test can prove that a hot path
// (plant step, controller step, rig loop, the sample ring's push) allocates nothing. Eigen's
// no-malloc guard only sees Eigen's own allocations; this sees std::vector, std::string and
// friends too. Release: every global operator new (replaced in alloc_counter.cpp). ASan build:
// every malloc and new, through ASan's allocator hooks, so that ASan keeps its own
// operator new/delete and their mismatch checks.
#include <cstddef>

namespace pneuforce::testing {

std::size_t allocation_count();

// Counts the allocations the calling thread makes while it lives.
class AllocationScope {
 public:
  AllocationScope() : start_(allocation_count()) {}
  std::size_t allocations() const { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace pneuforce::testing
