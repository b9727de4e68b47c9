// The allocation counter the hot-path tests rely on (tests/support/alloc_counter.hpp) counts,
// counts per thread, and in the ASan build leaves ASan's new/delete checks in force.
#include <gtest/gtest.h>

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
  std::thread([] { std::vector<int> elsewhere(10); }).join();
  // std::thread's own state is allocated here; the vector in the other thread is not counted.
  EXPECT_LE(scope.allocations(), 3u);
  EXPECT_GE(scope.allocations(), 2u);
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
