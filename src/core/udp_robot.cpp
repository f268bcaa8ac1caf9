#include "parasafe/udp_robot.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>

#include "parasafe/realtime.hpp"

namespace parasafe {

namespace {
timespec to_timespec(std::int64_t ns) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  return ts;
}
}  // namespace

UdpRobot::~UdpRobot() { close(); }

bool UdpRobot::open(const std::string& host, int port, std::int64_t period_ns, double timeout_s, std::string& error) {
  close();
  const std::string where = "udp://" + host + ":" + std::to_string(port);
  if (port < 1 || port > 65535) {
    error = where + ": port must be in 1..65535";
    return false;
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const int g = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res);
  if (g != 0 || res == nullptr) {
    error = where + ": unknown host (" + gai_strerror(g) + ")";
    return false;
  }
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  const bool connected = fd_ >= 0 && connect(fd_, res->ai_addr, res->ai_addrlen) == 0;
  freeaddrinfo(res);
  if (!connected) {
    error = where + ": cannot open a UDP socket (" + std::strerror(errno) + ")";
    close();
    return false;
  }
  closed_ = false;
  command_seq_ = 0;
  seq_.reset();
  std::random_device rd;
  do session_ = rd();
  while (session_ == 0);
  HelloPacket hello;
  hello.session = session_;
  hello.period_ns = static_cast<std::uint32_t>(period_ns);
  const std::int64_t end = monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  std::int64_t next_hello = 0;
  while (true) {
    const std::int64_t now = monotonic_ns();
    if (now >= end) break;
    if (now >= next_hello) {
      const std::size_t n = encode(hello, tx_);
      (void)send(fd_, tx_, n, 0);  // an unreachable port shows as ECONNREFUSED: retried until the timeout
      next_hello = now + 100000000;
    }
    pollfd p{fd_, POLLIN, 0};
    const timespec ts = to_timespec(std::min(next_hello, end) - now);
    if (ppoll(&p, 1, &ts, nullptr) <= 0) continue;
    const ssize_t n = recv(fd_, rx_, sizeof rx_, 0);
    if (n <= 0) continue;
    WelcomePacket w;
    if (decode(rx_, static_cast<std::size_t>(n), w) != DecodeStatus::kOk || w.session != session_) continue;
    if (static_cast<std::int64_t>(w.period_ns) != period_ns) {
      error = where + ": the robot runs a cycle of " + std::to_string(w.period_ns) + " ns, the controller " +
              std::to_string(period_ns) + " ns";
      close();
      return false;
    }
    welcome_ = w;
    return true;
  }
  char secs[32];
  std::snprintf(secs, sizeof secs, "%.1f", timeout_s);
  error = where + ": no answer within " + secs + " s (is the robot running?)";
  close();
  return false;
}

void UdpRobot::close() {
  if (fd_ < 0) return;
  ByePacket bye;
  bye.session = session_;
  bye.seq = command_seq_;
  const std::size_t n = encode(bye, tx_);
  (void)send(fd_, tx_, n, 0);
  ::close(fd_);
  fd_ = -1;
}

bool UdpRobot::receive_one(bool& got_new) {
  const ssize_t n = recv(fd_, rx_, sizeof rx_, MSG_DONTWAIT);
  if (n < 0) {
    // ECONNREFUSED: the ICMP error of an earlier send (the robot's port is closed), reported
    // once: read on. EAGAIN: empty. Anything else: nothing to read either, the deadline decides.
    return errno == ECONNREFUSED;
  }
  LinkCounters::add(counters_.received);
  const auto size = static_cast<std::size_t>(n);
  PacketKind kind;
  if (check_packet(rx_, size, kind) != DecodeStatus::kOk) {
    LinkCounters::add(counters_.corrupt);
    return true;
  }
  if (kind == PacketKind::kBye) {
    ByePacket bye;
    if (decode(rx_, size, bye) == DecodeStatus::kOk && bye.session == session_) closed_ = true;
    return true;
  }
  if (kind != PacketKind::kMeasurement) return true;  // a repeated WELCOME: nothing new
  MeasurementPacket p;
  if (decode(rx_, size, p) != DecodeStatus::kOk || p.session != session_) {
    LinkCounters::add(counters_.corrupt);
    return true;
  }
  std::int64_t lost_delta = 0;
  const auto verdict = seq_.classify(static_cast<std::uint64_t>(p.m.seq), lost_delta);
  if (lost_delta > 0) LinkCounters::add(counters_.lost, static_cast<std::uint64_t>(lost_delta));
  if (lost_delta < 0) counters_.lost.fetch_sub(1, std::memory_order_relaxed);
  if (verdict == SequenceTracker::Verdict::kDuplicate) {
    LinkCounters::add(counters_.duplicated);
  } else if (verdict == SequenceTracker::Verdict::kReordered) {
    LinkCounters::add(counters_.reordered);
  } else {
    if (got_new) LinkCounters::add(counters_.superseded);
    candidate_ = p;
    got_new = true;
  }
  return true;
}

ReadStatus UdpRobot::read(Measurement& m, std::int64_t deadline_ns) {
  bool got_new = false;
  while (true) {
    // everything that is already there: the newest measurement wins (as libfranka's client does)
    while (receive_one(got_new)) {
    }
    if (got_new) break;  // a goodbye behind it ends the next read
    if (closed_) return ReadStatus::kClosed;
    const std::int64_t now = monotonic_ns();
    if (now >= deadline_ns) {
      LinkCounters::add(counters_.timeouts);
      return ReadStatus::kTimeout;
    }
    pollfd p{fd_, POLLIN, 0};
    const timespec ts = to_timespec(deadline_ns - now);
    (void)ppoll(&p, 1, &ts, nullptr);
  }
  LinkCounters::add(counters_.accepted);
  m = candidate_.m;
  braking_.store(candidate_.braking, std::memory_order_relaxed);
  missed_commands_.store(candidate_.missed_commands, std::memory_order_relaxed);
  commands_ok_.store(candidate_.commands_ok, std::memory_order_relaxed);
  ack_.store(candidate_.ack, std::memory_order_relaxed);
  return ReadStatus::kNew;
}

void UdpRobot::write(const Command& c, std::uint64_t ack, bool reset) {
  CommandPacket p;
  p.session = session_;
  p.seq = ++command_seq_;
  p.ack = ack;
  p.reset = reset;
  p.tau = c.tau;
  p.mode = c.mode;
  p.fault = c.fault;
  const std::size_t n = encode(p, tx_);
  if (send(fd_, tx_, n, MSG_DONTWAIT) != static_cast<ssize_t>(n)) LinkCounters::add(counters_.send_errors);
}

RobotStatus UdpRobot::status() const {
  RobotStatus s;
  s.braking = braking_.load(std::memory_order_relaxed);
  s.missed_commands = missed_commands_.load(std::memory_order_relaxed);
  s.commands_ok = commands_ok_.load(std::memory_order_relaxed);
  s.ack = ack_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace parasafe
