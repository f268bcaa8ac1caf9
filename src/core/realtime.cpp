#include "parasafe/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <cstring>
#include <fstream>

namespace parasafe {

std::int64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t t_ns) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(t_ns / 1000000000);
  ts.tv_nsec = static_cast<long>(t_ns % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

int available_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return CPU_COUNT(&set);
}

RealtimeResult apply_realtime(const RealtimeRequest& req) {
  RealtimeResult r;
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  {
    std::ifstream f("/sys/kernel/realtime");
    int v = 0;
    r.rt_kernel = (f >> v) && v == 1;
  }
  std::string problems;
  auto note = [&problems](const std::string& what) { problems += (problems.empty() ? "" : "; ") + what; };
  if (req.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(req.cpu, &set);
    const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    r.pinned = e == 0;
    if (!r.pinned) note("CPU " + std::to_string(req.cpu) + " not granted (" + std::strerror(e) + ")");
  }
  if (req.priority > 0) {
    sched_param sp{};
    sp.sched_priority = req.priority;
    const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    r.fifo = e == 0;
    if (!r.fifo) note(std::string("SCHED_FIFO not permitted (") + std::strerror(e) + ")");
    if (r.fifo && req.lock_memory) {
      r.locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
      if (!r.locked) note(std::string("mlockall failed (") + std::strerror(errno) + ")");
    }
  }
  if (!problems.empty())
    r.warning = problems + (req.priority > 0 && !r.fifo ? ": running at normal priority, expect more jitter" : "");
  return r;
}

}  // namespace parasafe
