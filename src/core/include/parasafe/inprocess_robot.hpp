// The robot in the same process, for lock-step simulation: a measurement slot the simulator
// fills and a command slot the loop fills (triple buffers: no locks, no allocation). The
// simulator puts a measurement, waits for the loop's command, steps, and puts the next one: the
// loop runs the same code it runs against a real robot.
#pragma once

#include <atomic>
#include <cstdint>

#include "parasafe/robot_interface.hpp"
#include "parasafe/triple_buffer.hpp"

namespace parasafe {

struct CommandSlot {
  Command command;
  std::uint64_t ack = 0;  // the measurement it was computed from
  bool reset = false;
};

class InProcessRobot : public RobotInterface {
 public:
  // simulator side
  void put(const Measurement& m) { measurement_.write(m); }
  // the loop's newest command, waiting at most until ``deadline_ns``; false if none came
  bool take(CommandSlot& out, std::int64_t deadline_ns);
  void set_braking(bool braking) { braking_.store(braking, std::memory_order_relaxed); }
  // end the session: the loop's next read returns kClosed
  void close() { closed_.store(true, std::memory_order_release); }

  // loop side. Every measurement put is new to the loop (a repeated sequence number is the
  // simulator's way of saying "no new data this cycle"; the cycle judges it, the link counts it).
  ReadStatus read(Measurement& m, std::int64_t deadline_ns) override;
  void write(const Command& c, std::uint64_t ack, bool reset) override;
  RobotStatus status() const override;
  LinkStats stats() const override { return counters_.snapshot(); }

 private:
  TripleBuffer<Measurement> measurement_;
  TripleBuffer<CommandSlot> command_;
  SequenceTracker seq_;
  LinkCounters counters_;
  std::atomic<bool> closed_{false}, braking_{false};
  std::atomic<std::uint64_t> ack_{0};
};

}  // namespace parasafe
