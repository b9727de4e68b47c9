// The allocation counter the hot-path tests rely on (tests/support/alloc_counter.hpp) counts,
// counts per thread, and in the ASan build leaves ASan's new/delete checks in force.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"

namespace pneuforce::rig {
namespace {

TEST(AllocationCounter, CountsTheCallingThreadsAllocations) {
  pneuforce::testing::AllocationScope scope;
  auto one = std::make_unique<int>(1);
  std::vector<double> v(100);
  EXPECT_EQ(scope.allocations(), 2u);
}

TEST(AllocationCounter, AnotherThreadsAllocationsAreNotCounted) {
  std::atomic<int> phase{0};
  std::size_t theirs = 0;
  std::thread other([&] {
    while (phase.load() != 1) std::this_thread::yield();
    pneuforce::testing::AllocationScope mine;
    std::vector<int> elsewhere(10);
    theirs = mine.allocations();
    phase.store(2);
  });
  {
    pneuforce::testing::AllocationScope scope;
    phase.store(1);
    while (phase.load() != 2) std::this_thread::yield();
    EXPECT_EQ(scope.allocations(), 0u);
  }
  other.join();
  EXPECT_EQ(theirs, 1u);
}

#if defined(__SANITIZE_ADDRESS__)
TEST(AllocationCounter, MallocIsCountedUnderAsan) {
  pneuforce::testing::AllocationScope scope;
  void* volatile p = std::malloc(16);
  std::free(p);
  EXPECT_EQ(scope.allocations(), 1u);
}

int* volatile g_array = nullptr;
void delete_an_array_as_a_scalar() {
  g_array = new int[4];
  delete g_array;  // mismatch: ASan must see it (it would not with operator new replaced)
}

TEST(AllocationCounterDeathTest, AsanStillCatchesANewDeleteMismatch) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(delete_an_array_as_a_scalar(), "alloc-dealloc-mismatch");
}
#endif

}  // namespace
}  // namespace pneuforce::rig
