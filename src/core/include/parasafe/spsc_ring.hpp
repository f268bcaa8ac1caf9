// A lock-free single-producer single-consumer ring: the real-time thread pushes (per-cycle log
// records, events) without waiting or allocating, Python drains from another thread. The
// storage is allocated once, at construction. A push into a full ring drops the item and counts
// it: the real-time thread never waits for its reader.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace parasafe {

template <typename T>
class SpscRing {
 public:
  // ``capacity`` is rounded up to a power of two (at least 2).
  explicit SpscRing(std::size_t capacity) : mask_(round_up(capacity) - 1), items_(new T[mask_ + 1]) {}

  std::size_t capacity() const { return mask_ + 1; }

  // Producer side only. False (and counted) when the ring is full.
  bool push(const T& item) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) > mask_) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    items_[head & mask_] = item;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer side only. False when the ring is empty.
  bool pop(T& item) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    item = items_[tail & mask_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Items waiting (exact when called from either side while the other is idle).
  std::size_t size() const { return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  static std::size_t round_up(std::size_t n) {
    std::size_t c = 2;
    while (c < n) c <<= 1;
    return c;
  }

  const std::size_t mask_;
  std::unique_ptr<T[]> items_;
  // producer and consumer indices on their own cache lines (no false sharing between the threads)
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  alignas(64) std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace parasafe
