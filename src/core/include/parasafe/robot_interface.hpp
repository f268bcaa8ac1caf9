// What the real-time loop drives: the robot's side of one cycle, read a measurement (waiting at
// most until a deadline) and write a command. Implementations: UdpRobot (the twin server or a
// robot speaking docs/protocol.md), InProcessRobot (lock-step simulation in one process);
// docs/protocol.md describes how an EtherCAT master or a ros2_control SystemInterface would be one.
#pragma once

#include <atomic>
#include <cstdint>

#include "parasafe/io.hpp"

namespace parasafe {

enum class ReadStatus : std::uint8_t {
  kNew = 0,      // a new measurement
  kTimeout = 1,  // the deadline passed without one
  kClosed = 2,   // the robot ended the session
};

// What a link counted, per direction (a plain copy; the live counters are atomic).
struct LinkStats {
  std::uint64_t received = 0;    // datagrams (or slots) read
  std::uint64_t accepted = 0;    // new valid measurements handed to the loop
  std::uint64_t corrupt = 0;     // rejected: size, checksum, magic, version, kind, range, another session
  std::uint64_t duplicated = 0;  // a sequence number seen before
  std::uint64_t reordered = 0;   // older than the newest one, never seen before: arrived out of order
  std::uint64_t lost = 0;        // sequence numbers skipped and not arrived (yet)
  std::uint64_t superseded = 0;  // new but not used: a newer one arrived in the same read
  std::uint64_t timeouts = 0;    // reads that ended at their deadline without a new measurement
  std::uint64_t send_errors = 0; // commands the link could not send
};

struct LinkCounters {
  std::atomic<std::uint64_t> received{0}, accepted{0}, corrupt{0}, duplicated{0}, reordered{0}, lost{0},
      superseded{0}, timeouts{0}, send_errors{0};
  static void add(std::atomic<std::uint64_t>& c, std::uint64_t n = 1) { c.fetch_add(n, std::memory_order_relaxed); }
  LinkStats snapshot() const;
};

// The robot's own state that the last measurement reported (docs/protocol.md, measurement flags).
struct RobotStatus {
  bool braking = false;              // the drive watchdog's brake is engaged
  std::uint32_t missed_commands = 0; // consecutive cycles the robot went without a new valid command
  std::uint32_t commands_ok = 100;   // of its last 100 cycles, those with a new valid command
  std::uint64_t ack = 0;             // the newest command the robot applied
};

// Sequence numbers of one stream (1, 2, ...): new, duplicated or reordered, with the gaps. A
// window of the 64 numbers below the newest remembers which arrived: a late arrival inside it
// is told from a duplicate, and is taken back from the lost count. One further back counts as
// reordered and stays in the lost count (it cannot be told from a duplicate).
class SequenceTracker {
 public:
  enum class Verdict : std::uint8_t { kNew = 0, kDuplicate = 1, kReordered = 2 };
  // ``lost_delta``: how the count of lost numbers changes with this arrival (+gap, -1 or 0)
  Verdict classify(std::uint64_t seq, std::int64_t& lost_delta);
  std::uint64_t newest() const { return newest_; }
  void reset() { newest_ = 0, first_ = 0, window_ = 0; }

 private:
  std::uint64_t newest_ = 0;  // 0: none yet
  std::uint64_t first_ = 0;   // the first one seen: the numbers below it were never counted lost
  std::uint64_t window_ = 0;  // bit i: newest - 1 - i has arrived
};

class RobotInterface {
 public:
  virtual ~RobotInterface() = default;
  // The newest measurement since the last read, waiting at most until ``deadline_ns``
  // (CLOCK_MONOTONIC). On kNew ``m`` holds it; otherwise ``m`` is untouched.
  virtual ReadStatus read(Measurement& m, std::int64_t deadline_ns) = 0;
  // Send ``c``, computed from the measurement with sequence number ``ack``; ``reset`` asks the
  // robot to release its watchdog brake.
  virtual void write(const Command& c, std::uint64_t ack, bool reset) = 0;
  virtual RobotStatus status() const = 0;
  virtual LinkStats stats() const = 0;
};

}  // namespace parasafe
