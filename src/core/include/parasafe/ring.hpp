// A first-in first-out queue of fixed capacity: the storage is allocated once, at construction,
// and the per-cycle operations never allocate (the cycle's queues cannot grow).
#pragma once

#include <cstddef>
#include <vector>

namespace parasafe {

template <class T>
class Ring {
 public:
  explicit Ring(std::size_t capacity = 0) : slots_(capacity) {}

  std::size_t capacity() const { return slots_.size(); }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == slots_.size(); }
  void clear() {
    head_ = 0;
    size_ = 0;
  }

  // Appends at the back; a full ring (or one of capacity 0) refuses and returns false.
  bool push_back(const T& v) {
    if (full()) return false;
    slots_[index(size_)] = v;
    ++size_;
    return true;
  }
  // The caller checks !empty() first.
  void pop_front() {
    head_ = index(1);
    --size_;
  }
  T& front() { return slots_[head_]; }
  const T& front() const { return slots_[head_]; }
  T& back() { return slots_[index(size_ - 1)]; }
  const T& back() const { return slots_[index(size_ - 1)]; }
  // i-th element from the front, i < size()
  T& operator[](std::size_t i) { return slots_[index(i)]; }
  const T& operator[](std::size_t i) const { return slots_[index(i)]; }

 private:
  std::size_t index(std::size_t i) const { return (head_ + i) % slots_.size(); }

  std::vector<T> slots_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace parasafe
