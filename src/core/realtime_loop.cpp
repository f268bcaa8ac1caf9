#include "parasafe/realtime_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace parasafe {

namespace {
// The expected arrival of a measurement is its robot time plus the smallest transport offset seen
// so far. The offset may creep up by this much per cycle, so that it follows a drift of the
// robot's clock against the controller's of up to 20 ppm (two machines; on one host there is none).
constexpr std::int64_t kOffsetLeakNs = 20;
constexpr std::int64_t kWaitSliceNs = 20000000;  // 20 ms: how often a waiting loop looks at stop()
std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

void prefault_stack() {
  volatile unsigned char stack[64 * 1024];
  std::memset(const_cast<unsigned char*>(stack), 0, sizeof stack);
}
}  // namespace

RealtimeLoop::RealtimeLoop(RobotInterface& robot, Cycle& cycle, const LoopConfig& config)
    : robot_(robot),
      cycle_(cycle),
      cfg_(config),
      period_ns_(to_ns(config.period)),
      read_timeout_ns_(to_ns(config.read_timeout)),
      start_timeout_ns_(to_ns(config.start_timeout)),
      silence_timeout_ns_(to_ns(config.silence_timeout)),
      records_(static_cast<std::size_t>(std::max(config.record_capacity, 2))),
      events_(static_cast<std::size_t>(std::max(config.event_capacity, 2))),
      stats_(to_ns(config.deadline)) {}

RealtimeLoop::~RealtimeLoop() { stop(); }

bool RealtimeLoop::start(double stop_time) {
  if (started_.exchange(true)) return false;
  stop_time_ = stop_time;
  thread_ = std::thread([this] { run(); });
  return true;
}

void RealtimeLoop::stop() {
  stop_.store(true, std::memory_order_release);
  join();
}

void RealtimeLoop::join() {
  if (thread_.joinable()) thread_.join();
}

LoopCounters RealtimeLoop::counters() const {
  LoopCounters c;
  c.cycles = cycles_.load(std::memory_order_relaxed);
  c.fresh = fresh_.load(std::memory_order_relaxed);
  c.stale = stale_.load(std::memory_order_relaxed);
  c.late = late_.load(std::memory_order_relaxed);
  c.missed = missed_.load(std::memory_order_relaxed);
  c.max_consecutive_missed = max_missed_run_.load(std::memory_order_relaxed);
  return c;
}

void RealtimeLoop::emit(EventKind kind, std::int64_t cycle, double t, std::int32_t code, double value) {
  LoopEvent e;
  e.cycle = cycle;
  e.t = t;
  e.kind = kind;
  e.code = code;
  e.value = value;
  events_.push(e);
}

void RealtimeLoop::run() {
  RealtimeRequest req;
  req.priority = cfg_.priority;
  req.cpu = cfg_.cpu;
  req.lock_memory = cfg_.lock_memory;
  rt_ = apply_realtime(req);  // the one-line warning is Python's to print
  prefault_stack();
  running_.store(true, std::memory_order_release);

  Measurement m;
  Command c;
  bool have = false;          // a first measurement arrived
  std::int64_t offset = 0;    // expected arrival = robot time + offset (ns)
  std::int64_t grid_t = 0;    // robot time of the current cycle (ns)
  std::int64_t cycle = 0, missing_run = 0, fresh_seen = 0;
  std::int64_t last_new = monotonic_ns();
  const std::int64_t first_deadline = last_new + start_timeout_ns_;
  Mode mode = Mode::kTask;
  Fault fault = Fault::kNone;
  bool braking = false;

  while (!stop_.load(std::memory_order_acquire)) {
    const std::int64_t now = monotonic_ns();
    std::int64_t deadline;
    if (!have)
      deadline = std::min(now + kWaitSliceNs, first_deadline);
    else if (cfg_.lockstep)
      deadline = now + kWaitSliceNs;
    else
      deadline = grid_t + period_ns_ + offset + read_timeout_ns_;
    const ReadStatus status = robot_.read(m, deadline);
    const std::int64_t start = monotonic_ns();
    if (status == ReadStatus::kClosed) {
      emit(EventKind::kRobotClosed, cycle, m.t);
      break;
    }
    const bool fresh = status == ReadStatus::kNew;
    std::int64_t expected = start;
    if (fresh) {
      const std::int64_t t_ns = to_ns(m.t);
      if (!have) {
        have = true;
        emit(EventKind::kStarted, cycle, m.t, rt_.fifo ? 1 : 0);
      }
      // the first sample waited for the loop to start and the robot's clock starts with the
      // answer to it (docs/protocol.md, "The session"): the grid anchors on the second one
      if (++fresh_seen <= 2)
        offset = start - t_ns;
      else
        offset = std::min(offset + kOffsetLeakNs, start - t_ns);
      grid_t = t_ns;
      if (!cfg_.lockstep) {  // lock-step: no clock, every cycle starts when expected
        expected = t_ns + offset;
        if (start - expected > read_timeout_ns_) late_.fetch_add(1, std::memory_order_relaxed);
      }
      last_new = start;
      if (missing_run > 0) emit(EventKind::kMeasurementsBack, cycle, m.t, 0, static_cast<double>(missing_run));
      missing_run = 0;
    } else {
      if (!have) {
        if (start >= first_deadline) {
          emit(EventKind::kRobotSilent, cycle, 0.0, 0, (start - last_new) * 1e-9);
          break;
        }
        continue;
      }
      if (cfg_.lockstep) continue;  // the simulator is slower than real time: nothing is missing
      if (start - last_new > silence_timeout_ns_) {
        emit(EventKind::kRobotSilent, cycle, grid_t * 1e-9, 0, (start - last_new) * 1e-9);
        break;
      }
      grid_t += period_ns_;
      expected = grid_t + offset;
      if (missing_run++ == 0) emit(EventKind::kMeasurementsLost, cycle, grid_t * 1e-9);
    }

    cycle_.step(m, c);
    const int reset_left = reset_cycles_.load(std::memory_order_acquire);
    if (reset_left > 0) reset_cycles_.store(reset_left - 1, std::memory_order_release);
    robot_.write(c, static_cast<std::uint64_t>(m.seq), reset_left > 0);
    const std::int64_t end = monotonic_ns();

    CycleRecord r;
    r.cycle = cycle;
    r.seq = m.seq;
    r.t = fresh ? m.t : grid_t * 1e-9;
    r.start_ns = start;
    r.compute_ns = end - start;
    r.fresh = fresh;
    r.command = c;
    if (fresh) {
      const CycleTiming timing = stats_.add(expected, start, end);
      r.jitter_ns = timing.jitter_ns;
      r.missed = timing.missed;
      if (timing.missed) emit(EventKind::kDeadlineMissed, cycle, r.t, 0, (end - expected) * 1e-3);
      fresh_.fetch_add(1, std::memory_order_relaxed);
      missed_.store(stats_.missed(), std::memory_order_relaxed);
      max_missed_run_.store(stats_.max_consecutive_missed(), std::memory_order_relaxed);
    } else {
      stale_.fetch_add(1, std::memory_order_relaxed);
    }
    const RobotStatus rs = robot_.status();
    r.robot_braking = rs.braking;
    if (rs.braking != braking) emit(rs.braking ? EventKind::kRobotBraking : EventKind::kRobotReleased, cycle, r.t);
    braking = rs.braking;
    if (cycle == 0 || c.mode != mode)
      emit(EventKind::kModeChange, cycle, r.t, static_cast<std::int32_t>(c.mode));
    if (c.fault != fault && c.fault != Fault::kNone)
      emit(EventKind::kFault, cycle, r.t, static_cast<std::int32_t>(c.fault));
    mode = c.mode;
    fault = c.fault;
    records_.push(r);
    cycles_.store(static_cast<std::uint64_t>(++cycle), std::memory_order_relaxed);
    if (fresh && m.t >= stop_time_) break;
  }
  running_.store(false, std::memory_order_release);
  finished_.store(true, std::memory_order_release);
}

}  // namespace parasafe
