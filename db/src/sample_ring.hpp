#pragma once
// A single-producer single-consumer ring of fixed-width rows of doubles. The producer (a 1 kHz
// control loop) only copies into preallocated memory and publishes with one release store:
// it never blocks, never allocates and never takes a lock. The consumer is the writer thread.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>

namespace pneuforce::db {

class SampleRing {
 public:
  SampleRing(std::size_t columns, std::size_t min_rows) : columns_(columns) {
    while (capacity_ < min_rows) capacity_ <<= 1;
    mask_ = capacity_ - 1;
    slots_ = std::make_unique<double[]>(capacity_ * columns_);
  }

  // Producer side.
  bool push(const double* values) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_seen_ >= capacity_) {
      tail_seen_ = tail_.load(std::memory_order_acquire);
      if (head - tail_seen_ >= capacity_) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    std::memcpy(&slots_[(head & mask_) * columns_], values, columns_ * sizeof(double));
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer side: rows [tail, head) are readable until consume() hands them back.
  std::uint64_t tail() const noexcept { return tail_.load(std::memory_order_relaxed); }
  std::uint64_t head() const noexcept { return head_.load(std::memory_order_acquire); }
  const double* row(std::uint64_t index) const noexcept { return &slots_[(index & mask_) * columns_]; }
  void consume(std::uint64_t new_tail) noexcept { tail_.store(new_tail, std::memory_order_release); }

  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  std::size_t capacity() const noexcept { return capacity_; }
  std::size_t columns() const noexcept { return columns_; }

 private:
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
  std::size_t columns_;
  std::size_t capacity_ = 1;
  std::size_t mask_ = 0;
  std::unique_ptr<double[]> slots_;
  // Each index on its own cache line: the producer and the consumer do not share one.
  alignas(64) std::atomic<std::uint64_t> head_{0};
  alignas(64) std::uint64_t tail_seen_ = 0;  // producer's last view of tail_
  std::atomic<std::uint64_t> dropped_{0};
  alignas(64) std::atomic<std::uint64_t> tail_{0};
};

}  // namespace pneuforce::db
