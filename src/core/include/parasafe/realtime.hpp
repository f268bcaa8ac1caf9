// The real-time set-up of a thread and absolute-deadline pacing (Linux). On a kernel or an
// account that does not allow real-time scheduling the set-up says why in one line and the
// thread runs at normal priority: the loop still works, with the jitter the machine gives.
#pragma once

#include <cstdint>
#include <string>

namespace parasafe {

// CLOCK_MONOTONIC in ns: every time stamp of the bridge on one host.
std::int64_t monotonic_ns();

// Sleep until the absolute CLOCK_MONOTONIC time ``t_ns`` (clock_nanosleep with TIMER_ABSTIME:
// no drift from the time spent computing the deadline). Returns at once if it has passed.
void sleep_until_ns(std::int64_t t_ns);

struct RealtimeRequest {
  int priority = 0;  // SCHED_FIFO priority 1..99; 0: normal scheduling (no request)
  int cpu = -1;      // pin the thread to this CPU; -1: any
  bool lock_memory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE) with SCHED_FIFO: no page faults
};

struct RealtimeResult {
  bool fifo = false;      // the thread runs SCHED_FIFO at the requested priority
  bool locked = false;    // memory locked
  bool pinned = false;    // bound to the requested CPU
  bool rt_kernel = false; // /sys/kernel/realtime reads 1 (a PREEMPT_RT kernel)
  std::string warning;    // one line when something asked for was not granted, else empty
};

// Number of CPUs this process may run on.
int available_cpus();

// Apply ``req`` to the calling thread (call it from the thread, before its loop). Never throws.
// The timer slack of the thread is set to 1 ns in any case: a normal thread's default of 50 us
// would add up to 50 us to every sleep.
RealtimeResult apply_realtime(const RealtimeRequest& req);

// Wakes a loop at t0 + k * period (absolute deadlines). A late cycle does not move the grid: the
// next waits return at once until the loop has caught up, so that the loop keeps wall-clock pace.
class Pacer {
 public:
  // spin_ns: the last part of each wait is spent polling the clock instead of asleep, so that the
  // cycle starts at its deadline and not a timer wake-up later (tens of us on a kernel without
  // PREEMPT_RT, more in a VM); 0: sleep all the way
  explicit Pacer(std::int64_t period_ns, std::int64_t spin_ns = 0) : period_ns_(period_ns), spin_ns_(spin_ns) {}
  void start(std::int64_t t0_ns) { next_ns_ = t0_ns; }
  // sleep until the next deadline; returns it (the expected start of the cycle that begins now)
  std::int64_t wait() {
    const std::int64_t deadline = next_ns_;
    sleep_until_ns(deadline - spin_ns_);
    while (monotonic_ns() < deadline) {
    }
    next_ns_ += period_ns_;
    return deadline;
  }
  std::int64_t period_ns() const { return period_ns_; }
  std::int64_t spin_ns() const { return spin_ns_; }
  std::int64_t next_ns() const { return next_ns_; }

 private:
  std::int64_t period_ns_;
  std::int64_t spin_ns_;
  std::int64_t next_ns_ = 0;
};

}  // namespace parasafe
