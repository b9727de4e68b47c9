#pragma once
// Counts every call of the global operator new in this process, so that a test can prove that
// a hot path (plant step, controller step, rig loop) allocates nothing. Eigen's no-malloc guard
// only sees Eigen's own allocations; this sees std::vector, std::string and friends too.
#include <cstddef>

namespace pneuforce::testing {

std::size_t allocation_count();

// Counts the allocations made while it lives.
class AllocationScope {
 public:
  AllocationScope() : start_(allocation_count()) {}
  std::size_t allocations() const { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace pneuforce::testing
