// The real-time loop: its own thread drives a Cycle through a RobotInterface, one measurement in
// and one command out per cycle, and keeps deadline statistics. The robot's measurements trigger
// the cycles (on EtherCAT the bus master owns the clock: the RobotInterface does, and the loop
// follows it): the loop waits for the next measurement until the time it is due plus
// ``read_timeout``; a measurement that does not come is a stale cycle, run with the last one (the
// cycle bridges, then trips). Per-cycle records and events go through lock-free rings that Python
// drains; nothing on the loop's thread allocates, locks, logs or touches Python.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <thread>

#include "parasafe/cycle.hpp"
#include "parasafe/deadline_stats.hpp"
#include "parasafe/realtime.hpp"
#include "parasafe/robot_interface.hpp"
#include "parasafe/spsc_ring.hpp"

namespace parasafe {

// Field names are those of parasafe.bridge.settings.LoopSettings (SI units).
struct LoopConfig {
  double period = 0.0;           // s, the robot's cycle
  double deadline = 0.0;         // s after its expected start by which a cycle must have sent its command
  double read_timeout = 0.0;     // s after its expected arrival a measurement counts as missing
  double start_timeout = 0.0;    // s to wait for the first measurement
  double silence_timeout = 0.0;  // s without a measurement after which the loop ends
  bool lockstep = false;         // simulation: wait for every measurement, no deadlines
  int priority = 0;              // SCHED_FIFO priority (0: normal scheduling)
  int cpu = -1;                  // CPU to pin the loop to (-1: any)
  bool lock_memory = true;       // mlockall when SCHED_FIFO is granted
  int record_capacity = 0;       // per-cycle records the ring holds between two drains
  int event_capacity = 0;
};

// One cycle, as the loop saw it.
struct CycleRecord {
  std::int64_t cycle = 0;     // loop cycle index (0, 1, ...)
  std::int64_t seq = 0;       // sequence number of the measurement the cycle used
  double t = 0.0;             // s, its robot time
  std::int64_t start_ns = 0;  // CLOCK_MONOTONIC when the cycle started
  std::int64_t jitter_ns = 0; // start minus expected start (fresh cycles)
  std::int64_t compute_ns = 0;  // start to command sent
  bool fresh = false;         // a new measurement (false: bridged a missing one)
  bool missed = false;        // the command went out after the cycle's deadline
  bool robot_braking = false; // the robot reported its watchdog brake engaged
  Command command;
};

enum class EventKind : std::int8_t {
  kStarted = 0,              // first measurement; code: 1 if SCHED_FIFO was granted
  kModeChange = 1,           // code: the new Mode
  kFault = 2,                // code: the Fault the cycle reported
  kMeasurementsLost = 3,     // no measurement at the deadline: a run of stale cycles begins
  kMeasurementsBack = 4,     // value: stale cycles the run lasted
  kDeadlineMissed = 5,       // value: us after the expected start that the command went out
  kRobotBraking = 6,         // the robot reports its watchdog brake
  kRobotReleased = 7,        // the robot reports the brake released
  kRobotClosed = 8,          // the robot ended the session: the loop ends
  kRobotSilent = 9,          // value: s without a measurement: the loop ends
};

struct LoopEvent {
  std::int64_t cycle = 0;
  double t = 0.0;  // s, robot time of the cycle
  EventKind kind = EventKind::kStarted;
  std::int32_t code = 0;
  double value = 0.0;
};

struct LoopCounters {
  std::uint64_t cycles = 0, fresh = 0, stale = 0, late = 0, missed = 0, max_consecutive_missed = 0;
};

class RealtimeLoop {
 public:
  // Buffers (rings, histograms) are allocated here. ``robot`` and ``cycle`` must outlive the loop.
  RealtimeLoop(RobotInterface& robot, Cycle& cycle, const LoopConfig& config);
  ~RealtimeLoop();
  RealtimeLoop(const RealtimeLoop&) = delete;
  RealtimeLoop& operator=(const RealtimeLoop&) = delete;

  // start the thread; it ends by itself after the cycle whose robot time reaches ``stop_time``
  // (s), when the robot closes or goes silent, or at stop(). False if already started.
  bool start(double stop_time = std::numeric_limits<double>::infinity());
  void stop();       // ask the thread to end and join it
  bool running() const { return running_.load(std::memory_order_acquire); }
  bool finished() const { return finished_.load(std::memory_order_acquire); }
  void join();       // wait for the thread to end by itself
  // send the reset request with the next commands (it releases the robot's watchdog brake)
  void request_robot_reset(int cycles) { reset_cycles_.store(cycles, std::memory_order_release); }

  SpscRing<CycleRecord>& records() { return records_; }
  SpscRing<LoopEvent>& events() { return events_; }
  // live counters (atomic), and after the thread has ended the full statistics
  LoopCounters counters() const;
  const DeadlineStats& stats() const { return stats_; }
  const RealtimeResult& realtime() const { return rt_; }  // valid once running() or finished()

 private:
  void run();
  void emit(EventKind kind, std::int64_t cycle, double t, std::int32_t code = 0, double value = 0.0);

  RobotInterface& robot_;
  Cycle& cycle_;
  LoopConfig cfg_;
  std::int64_t period_ns_, read_timeout_ns_, start_timeout_ns_, silence_timeout_ns_;
  double stop_time_ = 0.0;
  SpscRing<CycleRecord> records_;
  SpscRing<LoopEvent> events_;
  DeadlineStats stats_;
  RealtimeResult rt_;
  std::thread thread_;
  std::atomic<bool> stop_{false}, running_{false}, finished_{false}, started_{false};
  std::atomic<int> reset_cycles_{0};
  std::atomic<std::uint64_t> cycles_{0}, fresh_{0}, stale_{0}, late_{0}, missed_{0}, max_missed_run_{0};
};

}  // namespace parasafe
