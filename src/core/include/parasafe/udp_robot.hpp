// The robot across UDP (docs/protocol.md): the controller's end of the bridge. A session opens
// with HELLO/WELCOME; then the robot streams a measurement every cycle and the loop answers each
// with a command. The socket is non-blocking and every buffer is a member: a cycle's read and
// write neither block past the deadline nor allocate.
#pragma once

#include <cstdint>
#include <string>

#include "parasafe/protocol.hpp"
#include "parasafe/robot_interface.hpp"

namespace parasafe {

class UdpRobot : public RobotInterface {
 public:
  UdpRobot() = default;
  ~UdpRobot() override;
  UdpRobot(const UdpRobot&) = delete;
  UdpRobot& operator=(const UdpRobot&) = delete;

  // Open a session with the robot at host:port, expecting a cycle of ``period_ns``: HELLO every
  // 100 ms until its WELCOME arrives, for at most ``timeout_s``. False with a one-line reason
  // (host unknown, no answer, another cycle). Not real-time (resolves the host name).
  bool open(const std::string& host, int port, std::int64_t period_ns, double timeout_s, std::string& error);
  // BYE to the robot, then close the socket.
  void close();
  bool is_open() const { return fd_ >= 0; }
  const WelcomePacket& welcome() const { return welcome_; }
  std::uint32_t session() const { return session_; }

  ReadStatus read(Measurement& m, std::int64_t deadline_ns) override;
  void write(const Command& c, std::uint64_t ack, bool reset) override;
  RobotStatus status() const override;
  LinkStats stats() const override { return counters_.snapshot(); }

 private:
  // one datagram: a new measurement goes to ``candidate_``; false when the socket is empty
  bool receive_one(bool& got_new);

  int fd_ = -1;
  std::uint32_t session_ = 0;
  WelcomePacket welcome_;
  SequenceTracker seq_;
  LinkCounters counters_;
  std::uint64_t command_seq_ = 0;
  bool closed_ = false;  // the robot said goodbye
  MeasurementPacket candidate_;
  std::atomic<bool> braking_{false};
  std::atomic<std::uint32_t> missed_commands_{0}, commands_ok_{100};
  std::atomic<std::uint64_t> ack_{0};
  std::uint8_t rx_[kMaxPacketSize + 64] = {};
  std::uint8_t tx_[kMaxPacketSize] = {};
};

}  // namespace parasafe
