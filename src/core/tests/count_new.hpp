// A replaced global operator new that counts every heap allocation of the process, for the C++
// tests of the real-time discipline (each includes it once, in its one translation unit):
// heap_allocations() is the count so far; a test compares it before and after what it runs.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace count_new {
inline std::atomic<long> allocations{0};
}  // namespace count_new

inline long heap_allocations() { return count_new::allocations.load(std::memory_order_relaxed); }

void* operator new(std::size_t n) {
  count_new::allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
