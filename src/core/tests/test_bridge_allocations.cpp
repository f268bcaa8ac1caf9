// The real-time loop allocates nothing once it runs: 10,000 cycles of the stand-in cycle through
// the in-process robot, then 10,000 through the UDP robot against a robot played by a thread of
// this test, with every operator new of the process counted (the test's own threads allocate
// nothing while the count runs). Exit status 0 and one line when both counts are 0.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <thread>
#include <vector>

#include "parasafe/inprocess_robot.hpp"
#include "parasafe/model.hpp"
#include "parasafe/pd_cycle.hpp"
#include "parasafe/protocol.hpp"
#include "parasafe/realtime.hpp"
#include "parasafe/realtime_loop.hpp"
#include "parasafe/trajectory.hpp"
#include "parasafe/udp_robot.hpp"
#include "count_new.hpp"
#include "parasafe_test_config.hpp"

using namespace parasafe;
using parasafe::test_config::bench;

namespace {

constexpr int kCycles = 10000;
constexpr int kWarmup = 100;

Measurement sample(const Robot& r, std::int64_t seq) {
  Measurement m;
  Vec9 q;
  int chain = -1;
  const Vec3 x(0.0, -0.05 + 1e-6 * static_cast<double>(seq), 0.0);
  inverse_kinematics(r, x, q, chain);
  m.seq = seq;
  m.t = static_cast<double>(seq - 1) * 1e-3;
  for (int i = 0; i < 3; ++i) {
    m.qa[i] = q[3 * i];
    m.qp[i] = q[3 * i + 1];
  }
  return m;
}

LoopConfig config(bool lockstep) {
  LoopConfig c;
  c.period = 1e-3;
  c.deadline = 0.5e-3;
  c.read_timeout = 0.5e-3;
  c.start_timeout = 5.0;
  c.silence_timeout = 5.0;
  c.lockstep = lockstep;
  c.record_capacity = 4 * kCycles;  // nobody drains while the count runs
  c.event_capacity = 4 * kCycles;
  return c;
}

PdConfig pd() {
  PdConfig c;
  c.kp = 1000.0;
  c.kd = 40.0;
  c.max_stale_cycles = 3;
  c.dt = 1e-3;
  return c;
}

long in_process(const Robot& r) {
  InProcessRobot robot;
  PdCycle cycle(r, pd());
  cycle.set_task(hold(Vec3(0.0, -0.05, 0.0), 0.0));
  RealtimeLoop loop(robot, cycle, config(true));
  loop.start();
  CommandSlot slot;
  long before = 0;
  for (int k = 1; k <= kWarmup + kCycles; ++k) {
    if (k == kWarmup + 1) before = heap_allocations();
    robot.put(sample(r, k));
    if (!robot.take(slot, monotonic_ns() + 1000000000)) {
      std::printf("in-process: no command for sample %d\n", k);
      std::exit(1);
    }
  }
  const long counted = heap_allocations() - before;
  robot.close();
  loop.stop();
  return counted;
}

// The robot's end of docs/protocol.md on a thread: answers the hello, streams samples at 1 kHz.
long over_udp(const Robot& r) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  const int port = ntohs(addr.sin_port);
  std::atomic<long> before{-1};
  std::thread fake([&] {
    std::uint8_t buf[kMaxPacketSize + 64];
    sockaddr_in peer{};
    socklen_t plen = sizeof peer;
    HelloPacket hello;
    while (true) {
      const ssize_t n = recvfrom(fd, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&peer), &plen);
      if (n > 0 && decode(buf, static_cast<std::size_t>(n), hello) == DecodeStatus::kOk) break;
    }
    WelcomePacket w;
    w.session = hello.session;
    w.period_ns = hello.period_ns;
    w.watchdog_cycles = 3;
    w.torque_limit = 50.0;
    sendto(fd, buf, encode(w, buf), 0, reinterpret_cast<sockaddr*>(&peer), plen);
    MeasurementPacket p;
    p.session = hello.session;
    Pacer pacer(1000000);
    pacer.start(monotonic_ns() + 50000000);
    for (int k = 1; k <= kWarmup + kCycles; ++k) {
      pacer.wait();
      if (k == kWarmup + 1) before.store(heap_allocations());
      p.m = sample(r, k);
      sendto(fd, buf, encode(p, buf), 0, reinterpret_cast<sockaddr*>(&peer), plen);
    }
    ByePacket bye;
    bye.session = hello.session;
    sendto(fd, buf, encode(bye, buf), 0, reinterpret_cast<sockaddr*>(&peer), plen);
  });
  UdpRobot robot;
  std::string error;
  if (!robot.open("127.0.0.1", port, 1000000, 5.0, error)) {
    std::printf("%s\n", error.c_str());
    std::exit(1);
  }
  PdCycle cycle(r, pd());
  cycle.set_task(hold(Vec3(0.0, -0.05, 0.0), 0.0));
  RealtimeLoop loop(robot, cycle, config(false));
  loop.start();
  loop.join();  // the fake's goodbye ends it
  const long counted = heap_allocations() - before.load();
  fake.join();
  // about one cycle per sample (a busy machine merges a few, or adds stale ones)
  if (loop.counters().cycles < static_cast<std::uint64_t>(kCycles * 9 / 10)) {
    std::printf("over UDP: only %llu cycles\n", static_cast<unsigned long long>(loop.counters().cycles));
    std::exit(1);
  }
  robot.close();
  close(fd);
  return counted;
}

}  // namespace

int main() {
  {  // the count sees an allocation (else a 0 below would prove nothing)
    const long c0 = heap_allocations();
    std::vector<int> v(8, 1);
    if (heap_allocations() == c0 || v[7] != 1) {
      std::printf("the allocation count does not see operator new\n");
      return 1;
    }
  }
  const Robot r = bench();
  const long a = in_process(r);
  const long b = over_udp(r);
  std::printf("allocations during %d cycles: in-process loop %ld, UDP loop %ld\n", kCycles, a, b);
  return a == 0 && b == 0 ? 0 : 1;
}
