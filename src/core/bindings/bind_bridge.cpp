// Bindings of the robot across a process boundary (docs/protocol.md): the packet codec, the
// robot interfaces, the stand-in cycle, the real-time loop and its statistics. Calls that wait
// release the GIL.
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <cstring>
#include <optional>
#include <vector>

#include "bindings.hpp"
#include "parasafe/inprocess_robot.hpp"
#include "parasafe/pd_cycle.hpp"
#include "parasafe/protocol.hpp"
#include "parasafe/realtime.hpp"
#include "parasafe/realtime_loop.hpp"
#include "parasafe/udp_robot.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace parasafe::bindings {

namespace {

using Bytes = nb::bytes;

// A cycle written in Python (a callable: Measurement -> Command), for running today's Python
// Controller through the real-time loop until the compiled controller replaces it. It takes the
// GIL and allocates on the loop's thread, which the compiled cycles never do (docs/core.md);
// an exception or a bad return value gives zero torque in safe_torque_off, and the first error's
// text is kept for the caller.
class PythonCycle final : public Cycle {
 public:
  explicit PythonCycle(nb::callable fn) : fn_(std::move(fn)) {}
  ~PythonCycle() override {
    nb::gil_scoped_acquire gil;
    fn_.reset();
  }
  void step(const Measurement& measurement, Command& command) override {
    nb::gil_scoped_acquire gil;
    try {
      command = nb::cast<Command>(fn_(measurement));
      ++calls_;
    } catch (const std::exception& e) {
      if (error_.empty()) error_ = e.what();
      command = Command{};
      command.mode = Mode::kSafeTorqueOff;
      command.x = command.x_d = Vec3::Constant(std::nan(""));
    }
  }
  const std::string& error() const { return error_; }
  std::int64_t calls() const { return calls_; }

 private:
  nb::object fn_;
  std::string error_;
  std::int64_t calls_ = 0;
};

template <typename Packet, std::size_t Size>
Bytes encode_packet(const Packet& p) {
  std::uint8_t buf[Size];
  const std::size_t n = encode(p, buf);
  return Bytes(reinterpret_cast<const char*>(buf), n);
}

template <typename Packet>
nb::tuple decode_packet(const Bytes& b) {
  Packet p;
  const DecodeStatus s = decode(reinterpret_cast<const std::uint8_t*>(b.c_str()), b.size(), p);
  if (s != DecodeStatus::kOk) return nb::make_tuple(s, nb::none());
  return nb::make_tuple(s, p);
}

// A 1-D or (n, 3) NumPy array that owns a copy of ``values``.
template <typename T>
nb::ndarray<nb::numpy, T> owned(std::vector<T>&& values, std::size_t rows, std::size_t cols) {
  auto* data = new std::vector<T>(std::move(values));
  nb::capsule owner(data, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  if (cols == 0) return nb::ndarray<nb::numpy, T>(data->data(), {rows}, owner);
  return nb::ndarray<nb::numpy, T>(data->data(), {rows, cols}, owner);
}

nb::dict percentiles_us(const Histogram& h) {
  nb::dict d;
  d["median"] = h.quantile_ns(0.5) * 1e-3;
  d["p99"] = h.quantile_ns(0.99) * 1e-3;
  d["p99.9"] = h.quantile_ns(0.999) * 1e-3;
  d["max"] = h.quantile_ns(1.0) * 1e-3;
  return d;
}

nb::dict stats_dict(const DeadlineStats& s) {
  nb::dict d;
  d["cycles"] = s.cycles();
  d["missed_deadlines"] = s.missed();
  d["missed_deadlines_fraction"] = s.cycles() ? static_cast<double>(s.missed()) / static_cast<double>(s.cycles()) : 0.0;
  d["max_consecutive_missed"] = s.max_consecutive_missed();
  d["deadline_us"] = s.deadline_ns() * 1e-3;
  d["jitter_us"] = percentiles_us(s.jitter());
  d["compute_us"] = percentiles_us(s.compute());
  return d;
}

nb::dict link_dict(const LinkStats& s) {
  nb::dict d;
  d["received"] = s.received;
  d["accepted"] = s.accepted;
  d["corrupt"] = s.corrupt;
  d["duplicated"] = s.duplicated;
  d["reordered"] = s.reordered;
  d["lost"] = s.lost;
  d["superseded"] = s.superseded;
  d["timeouts"] = s.timeouts;
  d["send_errors"] = s.send_errors;
  return d;
}

nb::dict realtime_dict(const RealtimeResult& r) {
  nb::dict d;
  d["fifo"] = r.fifo;
  d["locked"] = r.locked;
  d["pinned"] = r.pinned;
  d["rt_kernel"] = r.rt_kernel;
  d["warning"] = r.warning;
  return d;
}

// The records waiting in the loop's ring, as columns (arrays of one row per cycle).
nb::dict drain_records(RealtimeLoop& loop) {
  std::vector<CycleRecord> rs;
  {
    nb::gil_scoped_release release;
    rs.reserve(loop.records().size());
    CycleRecord r;
    while (loop.records().pop(r)) rs.push_back(r);
  }
  const std::size_t n = rs.size();
  std::vector<std::int64_t> cycle(n), seq(n), start(n), jitter(n), compute(n);
  std::vector<double> t(n), tau(3 * n), x(3 * n), x_d(3 * n), F_hat(3 * n);
  std::vector<std::int8_t> mode(n), fault(n);
  std::vector<std::uint8_t> fresh(n), missed(n), braking(n);
  for (std::size_t i = 0; i < n; ++i) {
    const CycleRecord& r = rs[i];
    cycle[i] = r.cycle;
    seq[i] = r.seq;
    t[i] = r.t;
    start[i] = r.start_ns;
    jitter[i] = r.jitter_ns;
    compute[i] = r.compute_ns;
    fresh[i] = r.fresh;
    missed[i] = r.missed;
    braking[i] = r.robot_braking;
    mode[i] = static_cast<std::int8_t>(r.command.mode);
    fault[i] = static_cast<std::int8_t>(r.command.fault);
    for (int k = 0; k < 3; ++k) {
      tau[3 * i + k] = r.command.tau[k];
      x[3 * i + k] = r.command.x[k];
      x_d[3 * i + k] = r.command.x_d[k];
      F_hat[3 * i + k] = r.command.F_hat[k];
    }
  }
  nb::dict d;
  d["cycle"] = owned(std::move(cycle), n, 0);
  d["seq"] = owned(std::move(seq), n, 0);
  d["t"] = owned(std::move(t), n, 0);
  d["start_ns"] = owned(std::move(start), n, 0);
  d["jitter_ns"] = owned(std::move(jitter), n, 0);
  d["compute_ns"] = owned(std::move(compute), n, 0);
  d["fresh"] = owned(std::move(fresh), n, 0);
  d["missed"] = owned(std::move(missed), n, 0);
  d["robot_braking"] = owned(std::move(braking), n, 0);
  d["mode"] = owned(std::move(mode), n, 0);
  d["fault"] = owned(std::move(fault), n, 0);
  d["tau"] = owned(std::move(tau), n, 3);
  d["x"] = owned(std::move(x), n, 3);
  d["x_d"] = owned(std::move(x_d), n, 3);
  d["F_hat"] = owned(std::move(F_hat), n, 3);
  return d;
}

std::vector<nb::tuple> drain_events(RealtimeLoop& loop) {
  std::vector<LoopEvent> es;
  {
    nb::gil_scoped_release release;
    LoopEvent e;
    while (loop.events().pop(e)) es.push_back(e);
  }
  std::vector<nb::tuple> out;
  out.reserve(es.size());
  for (const LoopEvent& e : es) out.push_back(nb::make_tuple(e.cycle, e.t, e.kind, e.code, e.value));
  return out;
}

nb::dict counters_dict(const RealtimeLoop& loop) {
  const LoopCounters c = loop.counters();
  nb::dict d;
  d["cycles"] = c.cycles;
  d["fresh"] = c.fresh;
  d["stale"] = c.stale;
  d["late"] = c.late;
  d["missed_deadlines"] = c.missed;
  d["max_consecutive_missed"] = c.max_consecutive_missed;
  d["records_dropped"] = static_cast<std::uint64_t>(const_cast<RealtimeLoop&>(loop).records().dropped());
  d["events_dropped"] = static_cast<std::uint64_t>(const_cast<RealtimeLoop&>(loop).events().dropped());
  return d;
}

std::int64_t deadline_after(double timeout_s) {
  return monotonic_ns() + static_cast<std::int64_t>(std::llround(timeout_s * 1e9));
}

}  // namespace

void bind_bridge(nb::module_& m) {
  // ------------------------------------------------------------------ the codec (protocol.hpp)
  m.attr("PROTOCOL_MAGIC") = kProtocolMagic;
  m.attr("PROTOCOL_VERSION") = kProtocolVersion;
  m.attr("HEADER_SIZE") = kHeaderSize;
  m.attr("HELLO_SIZE") = kHelloSize;
  m.attr("WELCOME_SIZE") = kWelcomeSize;
  m.attr("MEASUREMENT_SIZE") = kMeasurementSize;
  m.attr("COMMAND_SIZE") = kCommandSize;
  m.attr("BYE_SIZE") = kByeSize;
  nb::enum_<PacketKind>(m, "PacketKind", nb::is_arithmetic())
      .value("HELLO", PacketKind::kHello)
      .value("WELCOME", PacketKind::kWelcome)
      .value("MEASUREMENT", PacketKind::kMeasurement)
      .value("COMMAND", PacketKind::kCommand)
      .value("BYE", PacketKind::kBye);
  nb::enum_<DecodeStatus>(m, "DecodeStatus", nb::is_arithmetic())
      .value("OK", DecodeStatus::kOk)
      .value("SIZE", DecodeStatus::kSize)
      .value("CHECKSUM", DecodeStatus::kChecksum)
      .value("MAGIC", DecodeStatus::kMagic)
      .value("VERSION", DecodeStatus::kVersion)
      .value("KIND", DecodeStatus::kKind)
      .value("RANGE", DecodeStatus::kRange);
  nb::class_<HelloPacket>(m, "HelloPacket")
      .def(nb::init<>())
      .def_rw("session", &HelloPacket::session)
      .def_rw("period_ns", &HelloPacket::period_ns);
  nb::class_<WelcomePacket>(m, "WelcomePacket")
      .def(nb::init<>())
      .def_rw("session", &WelcomePacket::session)
      .def_rw("period_ns", &WelcomePacket::period_ns)
      .def_rw("watchdog_cycles", &WelcomePacket::watchdog_cycles)
      .def_rw("has_imu", &WelcomePacket::has_imu)
      .def_rw("torque_limit", &WelcomePacket::torque_limit);
  nb::class_<MeasurementPacket>(m, "MeasurementPacket")
      .def(nb::init<>())
      .def_rw("session", &MeasurementPacket::session)
      .def_rw("ack", &MeasurementPacket::ack)
      .def_rw("send_ns", &MeasurementPacket::send_ns)
      .def_rw("braking", &MeasurementPacket::braking)
      .def_rw("missed_commands", &MeasurementPacket::missed_commands)
      .def_rw("commands_ok", &MeasurementPacket::commands_ok)
      .def_rw("m", &MeasurementPacket::m);
  nb::class_<CommandPacket>(m, "CommandPacket")
      .def(nb::init<>())
      .def_rw("session", &CommandPacket::session)
      .def_rw("seq", &CommandPacket::seq)
      .def_rw("ack", &CommandPacket::ack)
      .def_rw("reset", &CommandPacket::reset)
      .def_rw("tau", &CommandPacket::tau)
      .def_rw("mode", &CommandPacket::mode)
      .def_rw("fault", &CommandPacket::fault);
  nb::class_<ByePacket>(m, "ByePacket")
      .def(nb::init<>())
      .def_rw("session", &ByePacket::session)
      .def_rw("seq", &ByePacket::seq);
  m.def("encode", &encode_packet<HelloPacket, kHelloSize>, "packet"_a);
  m.def("encode", &encode_packet<WelcomePacket, kWelcomeSize>, "packet"_a);
  m.def("encode", &encode_packet<MeasurementPacket, kMeasurementSize>, "packet"_a);
  m.def("encode", &encode_packet<CommandPacket, kCommandSize>, "packet"_a);
  m.def("encode", &encode_packet<ByePacket, kByeSize>, "packet"_a);
  m.def(
      "check_packet",
      [](const Bytes& b) {
        PacketKind kind = PacketKind::kHello;
        const DecodeStatus s = check_packet(reinterpret_cast<const std::uint8_t*>(b.c_str()), b.size(), kind);
        return s == DecodeStatus::kOk ? nb::make_tuple(s, kind) : nb::make_tuple(s, nb::none());
      },
      "data"_a, "(status, kind or None) of a datagram");
  m.def("decode_hello", &decode_packet<HelloPacket>, "data"_a);
  m.def("decode_welcome", &decode_packet<WelcomePacket>, "data"_a);
  m.def("decode_measurement", &decode_packet<MeasurementPacket>, "data"_a);
  m.def("decode_command", &decode_packet<CommandPacket>, "data"_a);
  m.def("decode_bye", &decode_packet<ByePacket>, "data"_a);

  nb::enum_<SequenceTracker::Verdict>(m, "SequenceVerdict", nb::is_arithmetic())
      .value("NEW", SequenceTracker::Verdict::kNew)
      .value("DUPLICATE", SequenceTracker::Verdict::kDuplicate)
      .value("REORDERED", SequenceTracker::Verdict::kReordered);
  nb::class_<SequenceTracker>(m, "SequenceTracker", "new / duplicate / reordered, and the gaps, of one stream")
      .def(nb::init<>())
      .def(
          "classify",
          [](SequenceTracker& s, std::uint64_t seq) {
            std::int64_t lost_delta = 0;
            const auto v = s.classify(seq, lost_delta);
            return nb::make_tuple(v, lost_delta);
          },
          "seq"_a, "(verdict, change of the lost count)")
      .def_prop_ro("newest", &SequenceTracker::newest)
      .def("reset", &SequenceTracker::reset);

  // ------------------------------------------------------------------ clocks and threads
  m.def("monotonic_ns", &monotonic_ns);
  m.def(
      "sleep_until_ns", [](std::int64_t t) { sleep_until_ns(t); }, "t_ns"_a, nb::call_guard<nb::gil_scoped_release>());
  m.def("available_cpus", &available_cpus);
  m.def(
      "apply_realtime",
      [](int priority, int cpu, bool lock_memory) {
        RealtimeRequest req;
        req.priority = priority;
        req.cpu = cpu;
        req.lock_memory = lock_memory;
        return realtime_dict(apply_realtime(req));
      },
      "priority"_a, "cpu"_a = -1, "lock_memory"_a = true, "real-time set-up of the calling thread (realtime.hpp)");
  nb::class_<Pacer>(m, "Pacer", "absolute-deadline pacing (clock_nanosleep TIMER_ABSTIME, then spin_ns of polling)")
      .def(nb::init<std::int64_t, std::int64_t>(), "period_ns"_a, "spin_ns"_a = 0)
      .def("start", &Pacer::start, "t0_ns"_a)
      .def("wait", &Pacer::wait, nb::call_guard<nb::gil_scoped_release>(), "sleep to the next deadline; returns it")
      .def_prop_ro("period_ns", &Pacer::period_ns)
      .def_prop_ro("spin_ns", &Pacer::spin_ns)
      .def_prop_ro("next_ns", &Pacer::next_ns);
  nb::class_<DeadlineStats>(m, "DeadlineStats", "per-cycle jitter, compute time and missed deadlines")
      .def(nb::init<std::int64_t>(), "deadline_ns"_a)
      .def(
          "add",
          [](DeadlineStats& s, std::int64_t expected, std::int64_t start, std::int64_t end) {
            const CycleTiming c = s.add(expected, start, end);
            return nb::make_tuple(c.jitter_ns, c.compute_ns, c.missed);
          },
          "expected_ns"_a, "start_ns"_a, "end_ns"_a, "(jitter_ns, compute_ns, missed)")
      .def("summary", &stats_dict);

  // ------------------------------------------------------------------ robot interfaces
  nb::enum_<ReadStatus>(m, "ReadStatus", nb::is_arithmetic())
      .value("NEW", ReadStatus::kNew)
      .value("TIMEOUT", ReadStatus::kTimeout)
      .value("CLOSED", ReadStatus::kClosed);
  nb::class_<RobotInterface>(m, "RobotInterface", "read a measurement with a deadline, write a command")
      .def(
          "read",
          [](RobotInterface& r, double timeout_s) {
            Measurement meas;
            ReadStatus s;
            {
              nb::gil_scoped_release release;
              s = r.read(meas, deadline_after(timeout_s));
            }
            return nb::make_tuple(s, meas);
          },
          "timeout_s"_a)
      .def("write", &RobotInterface::write, "command"_a, "ack"_a, "reset"_a = false)
      .def("stats", [](const RobotInterface& r) { return link_dict(r.stats()); })
      .def("status", [](const RobotInterface& r) {
        const RobotStatus s = r.status();
        nb::dict d;
        d["braking"] = s.braking;
        d["missed_commands"] = s.missed_commands;
        d["commands_ok"] = s.commands_ok;
        d["ack"] = s.ack;
        return d;
      });
  nb::class_<UdpRobot, RobotInterface>(m, "UdpRobot", "the robot across UDP (docs/protocol.md)")
      .def(nb::init<>())
      .def(
          "open",
          [](UdpRobot& r, const std::string& host, int port, double period_s, double timeout_s) {
            std::string error;
            bool ok;
            {
              nb::gil_scoped_release release;
              ok = r.open(host, port, std::llround(period_s * 1e9), timeout_s, error);
            }
            return nb::make_tuple(ok, error);
          },
          "host"_a, "port"_a, "period_s"_a, "timeout_s"_a, "(opened, one-line reason if not)")
      .def("close", &UdpRobot::close)
      .def_prop_ro("is_open", &UdpRobot::is_open)
      .def_prop_ro("session", &UdpRobot::session)
      .def_prop_ro("welcome", &UdpRobot::welcome);
  nb::class_<CommandSlot>(m, "CommandSlot")
      .def_ro("command", &CommandSlot::command)
      .def_ro("ack", &CommandSlot::ack)
      .def_ro("reset", &CommandSlot::reset);
  nb::class_<InProcessRobot, RobotInterface>(m, "InProcessRobot", "the robot in this process (lock-step simulation)")
      .def(nb::init<>())
      .def("put", &InProcessRobot::put, "measurement"_a)
      .def(
          "take",
          [](InProcessRobot& r, double timeout_s) -> std::optional<CommandSlot> {
            CommandSlot s;
            bool ok;
            {
              nb::gil_scoped_release release;
              ok = r.take(s, deadline_after(timeout_s));
            }
            if (!ok) return std::nullopt;
            return s;
          },
          "timeout_s"_a, "the loop's newest command, or None after timeout_s")
      .def("set_braking", &InProcessRobot::set_braking, "braking"_a)
      .def("close", &InProcessRobot::close);

  // ------------------------------------------------------------------ cycles
  nb::class_<Cycle>(m, "Cycle", "what the real-time loop drives (cycle.hpp)")
      .def("step", [](Cycle& c, const Measurement& meas) {
        Command cmd;
        c.step(meas, cmd);
        return cmd;
      });
  nb::class_<PythonCycle, Cycle>(m, "PythonCycle",
                                 "a cycle written in Python (Measurement -> Command); takes the GIL on the loop's thread")
      .def(nb::init<nb::callable>(), "step"_a)
      .def_prop_ro("error", &PythonCycle::error)
      .def_prop_ro("calls", &PythonCycle::calls);
  nb::class_<PdConfig>(m, "PdConfig")
      .def(nb::init<>())
      .def_rw("kp", &PdConfig::kp)
      .def_rw("kd", &PdConfig::kd)
      .def_rw("max_stale_cycles", &PdConfig::max_stale_cycles)
      .def_rw("dt", &PdConfig::dt);
  nb::class_<PdCycle, Cycle>(m, "PdCycle", "the stand-in cycle: a joint PD on the task, zero torque when data stop")
      .def(nb::init<const Robot&, const PdConfig&>(), "robot"_a, "config"_a)
      .def("set_task", &PdCycle::set_task, "task"_a)
      .def("request_reset", &PdCycle::request_reset)
      .def_prop_ro("tripped", &PdCycle::tripped)
      .def_prop_ro("fault", &PdCycle::fault)
      .def_prop_ro("stale", &PdCycle::stale);

  // ------------------------------------------------------------------ the loop
  nb::enum_<EventKind>(m, "EventKind", nb::is_arithmetic())
      .value("STARTED", EventKind::kStarted)
      .value("MODE_CHANGE", EventKind::kModeChange)
      .value("FAULT", EventKind::kFault)
      .value("MEASUREMENTS_LOST", EventKind::kMeasurementsLost)
      .value("MEASUREMENTS_BACK", EventKind::kMeasurementsBack)
      .value("DEADLINE_MISSED", EventKind::kDeadlineMissed)
      .value("ROBOT_BRAKING", EventKind::kRobotBraking)
      .value("ROBOT_RELEASED", EventKind::kRobotReleased)
      .value("ROBOT_CLOSED", EventKind::kRobotClosed)
      .value("ROBOT_SILENT", EventKind::kRobotSilent);
  nb::class_<LoopConfig>(m, "LoopConfig")
      .def(nb::init<>())
      .def_rw("period", &LoopConfig::period)
      .def_rw("deadline", &LoopConfig::deadline)
      .def_rw("read_timeout", &LoopConfig::read_timeout)
      .def_rw("start_timeout", &LoopConfig::start_timeout)
      .def_rw("silence_timeout", &LoopConfig::silence_timeout)
      .def_rw("lockstep", &LoopConfig::lockstep)
      .def_rw("priority", &LoopConfig::priority)
      .def_rw("cpu", &LoopConfig::cpu)
      .def_rw("lock_memory", &LoopConfig::lock_memory)
      .def_rw("record_capacity", &LoopConfig::record_capacity)
      .def_rw("event_capacity", &LoopConfig::event_capacity);
  nb::class_<RealtimeLoop>(m, "RealtimeLoop", "the real-time loop's thread (realtime_loop.hpp)")
      .def(nb::init<RobotInterface&, Cycle&, const LoopConfig&>(), "robot"_a, "cycle"_a, "config"_a,
           nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>())
      .def("start", &RealtimeLoop::start, "stop_time"_a = std::numeric_limits<double>::infinity())
      .def("stop", &RealtimeLoop::stop, nb::call_guard<nb::gil_scoped_release>())
      .def(
          "wait",
          [](RealtimeLoop& loop, double timeout_s) {
            nb::gil_scoped_release release;
            const std::int64_t end = deadline_after(timeout_s);
            while (!loop.finished() && monotonic_ns() < end) sleep_until_ns(std::min(monotonic_ns() + 1000000, end));
            if (loop.finished()) loop.join();
            return loop.finished();
          },
          "timeout_s"_a, "wait up to timeout_s for the loop to end by itself; True if it has")
      .def_prop_ro("running", &RealtimeLoop::running)
      .def_prop_ro("finished", &RealtimeLoop::finished)
      .def("request_robot_reset", &RealtimeLoop::request_robot_reset, "cycles"_a)
      .def("drain_records", &drain_records, "the per-cycle records waiting in the ring, as columns")
      .def("drain_events", &drain_events, "[(cycle, t, kind, code, value)] waiting in the event ring")
      .def("counters", &counters_dict, "live counters")
      .def(
          "stats",
          [](const RealtimeLoop& loop) {
            if (!loop.finished()) throw nb::value_error("the loop's statistics are read once it has ended");
            return stats_dict(loop.stats());
          },
          "deadline statistics (after the loop has ended)")
      .def_prop_ro("realtime", [](const RealtimeLoop& loop) {
        if (!loop.running() && !loop.finished()) throw nb::value_error("the loop has not started yet");
        return realtime_dict(loop.realtime());
      });
}

}  // namespace parasafe::bindings
