// The newest value from one writer thread to one reader thread, lock-free and wait-free: the
// writer fills its back buffer and swaps it with the middle one; the reader swaps the middle one
// into its front buffer when it is new. Neither ever sees a half-written value, neither waits.
// Used for slots where only the latest value matters (a measurement, a command, a new task).
#pragma once

#include <atomic>
#include <cstdint>

namespace parasafe {

template <typename T>
class TripleBuffer {
 public:
  // Writer side: publish ``value`` (replaces an unread older one).
  void write(const T& value) {
    buffers_[back_] = value;
    back_ = middle_.exchange(static_cast<std::uint8_t>(back_ | kNew), std::memory_order_acq_rel) & kIndex;
  }

  // Reader side: true and the newest value when one was written since the last read.
  bool read(T& value) {
    if (!(middle_.load(std::memory_order_acquire) & kNew)) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    value = buffers_[front_];
    return true;
  }

  // Reader side: whether a value waits (without taking it).
  bool has_new() const { return (middle_.load(std::memory_order_acquire) & kNew) != 0; }

 private:
  static constexpr std::uint8_t kIndex = 0x3, kNew = 0x4;
  T buffers_[3]{};
  std::uint8_t back_ = 0;   // the writer's
  std::uint8_t front_ = 1;  // the reader's
  std::atomic<std::uint8_t> middle_{2};
};

}  // namespace parasafe
