#include "parasafe/inprocess_robot.hpp"

#include <algorithm>

#include "parasafe/realtime.hpp"

namespace parasafe {

namespace {
constexpr std::int64_t kPollNs = 10000;  // 10 us between looks at a slot
}

ReadStatus InProcessRobot::read(Measurement& m, std::int64_t deadline_ns) {
  while (!measurement_.read(m)) {
    if (closed_.load(std::memory_order_acquire)) return ReadStatus::kClosed;
    const std::int64_t now = monotonic_ns();
    if (now >= deadline_ns) {
      LinkCounters::add(counters_.timeouts);
      return ReadStatus::kTimeout;
    }
    sleep_until_ns(std::min(now + kPollNs, deadline_ns));
  }
  LinkCounters::add(counters_.received);
  LinkCounters::add(counters_.accepted);
  std::int64_t lost_delta = 0;
  const auto verdict = seq_.classify(static_cast<std::uint64_t>(m.seq), lost_delta);
  if (verdict == SequenceTracker::Verdict::kDuplicate) LinkCounters::add(counters_.duplicated);
  if (verdict == SequenceTracker::Verdict::kReordered) LinkCounters::add(counters_.reordered);
  if (lost_delta > 0) LinkCounters::add(counters_.lost, static_cast<std::uint64_t>(lost_delta));
  if (lost_delta < 0) counters_.lost.fetch_sub(1, std::memory_order_relaxed);
  return ReadStatus::kNew;
}

void InProcessRobot::write(const Command& c, std::uint64_t ack, bool reset) {
  CommandSlot s;
  s.command = c;
  s.ack = ack;
  s.reset = reset;
  command_.write(s);
}

bool InProcessRobot::take(CommandSlot& out, std::int64_t deadline_ns) {
  while (!command_.read(out)) {
    const std::int64_t now = monotonic_ns();
    if (now >= deadline_ns) return false;
    sleep_until_ns(std::min(now + kPollNs, deadline_ns));
  }
  ack_.store(out.ack, std::memory_order_relaxed);
  return true;
}

RobotStatus InProcessRobot::status() const {
  RobotStatus s;
  s.braking = braking_.load(std::memory_order_relaxed);
  s.ack = ack_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace parasafe
