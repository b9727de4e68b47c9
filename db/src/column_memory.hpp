#pragma once
// Memory for the long columns of a log (a one-hour 1 kHz channel is 29 MB of doubles).
#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pneuforce::db {

// Reserves n values and, when the vector is still empty, asks the kernel to back them with huge
// pages (Linux THP in "madvise" mode, Debian's default): filling 29 MB page by 4 KB page was a
// third of reading a one-hour log on our VM, where a page fault is dear (docs/benchmarks.md).
// Advice only: without THP the vector is the same.
inline void reserve_column(std::vector<double>& v, std::size_t n) {
  v.reserve(n);
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  if (!v.empty() || v.capacity() * sizeof(double) < 2 * kHuge) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t end = begin + v.capacity() * sizeof(double);
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1), last = end & ~(kHuge - 1);
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#endif
}

}  // namespace pneuforce::db
