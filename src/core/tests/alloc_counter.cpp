// A malloc interposer for the real-time tests: loaded with LD_PRELOAD into a process that runs
// the core, it counts every malloc, calloc, realloc, aligned allocation and free (operator new
// and Eigen's allocations end in these) while armed. tests/test_core_realtime.py arms it around
// thousands of Controller cycles run in C++ and asserts that none allocated.
//
//   g++ -std=c++17 -O2 -shared -fPIC alloc_counter.cpp -o liballoc_counter.so -ldl
#include <dlfcn.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>

namespace {

std::atomic<bool> armed{false};
std::atomic<long> allocations{0};
std::atomic<long> frees{0};

template <typename F>
F next(const char* name) {
  return reinterpret_cast<F>(dlsym(RTLD_NEXT, name));
}

// dlsym itself may call calloc before the real one is known: serve those from a static arena
alignas(16) char bootstrap[4096];
std::size_t bootstrap_used = 0;

void* from_bootstrap(std::size_t size) {
  const std::size_t start = (bootstrap_used + 15) & ~static_cast<std::size_t>(15);
  if (start + size > sizeof(bootstrap)) return nullptr;
  bootstrap_used = start + size;
  return bootstrap + start;
}

bool in_bootstrap(void* p) {
  return static_cast<char*>(p) >= bootstrap && static_cast<char*>(p) < bootstrap + sizeof(bootstrap);
}

void count() {
  if (armed.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

extern "C" {

void alloc_counter_arm() {
  allocations = 0;
  frees = 0;
  armed = true;
}
void alloc_counter_disarm() { armed = false; }
long alloc_counter_allocations() { return allocations.load(); }
long alloc_counter_frees() { return frees.load(); }

void* malloc(std::size_t size) {
  static auto real = next<void* (*)(std::size_t)>("malloc");
  count();
  return real(size);
}

void* calloc(std::size_t n, std::size_t size) {
  static bool resolving = false;
  using Calloc = void* (*)(std::size_t, std::size_t);
  static Calloc real = nullptr;
  if (!real) {
    if (resolving) return from_bootstrap(n * size);
    resolving = true;
    real = next<Calloc>("calloc");
    resolving = false;
  }
  count();
  return real(n, size);
}

void* realloc(void* p, std::size_t size) {
  static auto real = next<void* (*)(void*, std::size_t)>("realloc");
  count();
  return real(p, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  static auto real = next<int (*)(void**, std::size_t, std::size_t)>("posix_memalign");
  count();
  return real(out, alignment, size);
}

void* aligned_alloc(std::size_t alignment, std::size_t size) {
  static auto real = next<void* (*)(std::size_t, std::size_t)>("aligned_alloc");
  count();
  return real(alignment, size);
}

void* memalign(std::size_t alignment, std::size_t size) {
  static auto real = next<void* (*)(std::size_t, std::size_t)>("memalign");
  count();
  return real(alignment, size);
}

void free(void* p) {
  static auto real = next<void (*)(void*)>("free");
  if (!p || in_bootstrap(p)) return;
  if (armed.load(std::memory_order_relaxed)) frees.fetch_add(1, std::memory_order_relaxed);
  real(p);
}

}  // extern "C"
