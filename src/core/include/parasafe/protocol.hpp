// The bridge's wire format (docs/protocol.md): fixed-size little-endian UDP datagrams, one per
// cycle each way, each ending in a CRC-32. The codec lives here only; the Python twin server and
// the C++ UDP client both call it.
#pragma once

#include "parasafe/crc32.hpp"

#include <cstddef>
#include <cstdint>

#include "parasafe/io.hpp"

namespace parasafe {

constexpr std::uint32_t kProtocolMagic = 0x46415350u;  // the bytes "PSAF" read as a little-endian u32
constexpr std::uint16_t kProtocolVersion = 1;

enum class PacketKind : std::uint8_t {
  kHello = 1,        // controller -> robot: open a session
  kWelcome = 2,      // robot -> controller: the session is open, the robot's constants
  kMeasurement = 3,  // robot -> controller, every cycle
  kCommand = 4,      // controller -> robot, every cycle
  kBye = 5,          // either way: the sender stops
};

// Packet sizes in bytes, CRC included (docs/protocol.md has the byte layout).
constexpr std::size_t kHeaderSize = 24;  // magic, version, kind, flags, session, size, seq
constexpr std::size_t kHelloSize = 32;
constexpr std::size_t kWelcomeSize = 48;
constexpr std::size_t kMeasurementSize = 200;
constexpr std::size_t kCommandSize = 64;
constexpr std::size_t kByeSize = 28;
constexpr std::size_t kMaxPacketSize = kMeasurementSize;

// Header flag bits, by kind.
constexpr std::uint8_t kFlagImu = 0x01;      // measurement: the IMU fields hold a sample; welcome: the robot has an IMU
constexpr std::uint8_t kFlagBraking = 0x02;  // measurement: the drive watchdog's brake is engaged
constexpr std::uint8_t kFlagReset = 0x01;    // command: reset request (releases the watchdog brake)

enum class DecodeStatus : std::uint8_t {
  kOk = 0,
  kSize,      // shorter than a header, or not the size of its kind
  kChecksum,  // CRC-32 mismatch: any corrupted byte
  kMagic,     // not a parasafe packet
  kVersion,   // another protocol version
  kKind,      // unknown kind, or another kind than asked for
  kRange,     // a field outside its range: an unknown mode or fault code, a non-finite torque
};

struct HelloPacket {
  std::uint32_t session = 0;  // chosen by the controller, echoed in every packet of the session
  std::uint32_t period_ns = 0;  // the cycle the controller expects
};

struct WelcomePacket {
  std::uint32_t session = 0;
  std::uint32_t period_ns = 0;        // the robot's cycle
  std::uint32_t watchdog_cycles = 0;  // cycles without a valid command before the drives brake
  bool has_imu = false;               // measurements carry IMU samples
  double torque_limit = 0.0;          // Nm per motor
};

struct MeasurementPacket {
  std::uint32_t session = 0;
  std::uint64_t ack = 0;        // seq of the newest command the robot applied (0: none yet)
  std::int64_t send_ns = 0;     // the robot's CLOCK_MONOTONIC when it sent this packet
  bool braking = false;         // the drive watchdog's brake is engaged
  std::uint32_t missed_commands = 0;  // consecutive cycles without a new valid command
  std::uint32_t commands_ok = 0;      // of the last 100 cycles, those with a new valid command
  Measurement m;                // m.seq is the packet's sequence number (1, 2, ...)
};

struct CommandPacket {
  std::uint32_t session = 0;
  std::uint64_t seq = 0;  // the controller's counter (1, 2, ...)
  std::uint64_t ack = 0;  // seq of the measurement this command was computed from
  bool reset = false;     // reset request
  Vec3 tau = Vec3::Zero();  // Nm
  Mode mode = Mode::kTask;
  Fault fault = Fault::kNone;
};

struct ByePacket {
  std::uint32_t session = 0;
  std::uint64_t seq = 0;
};

// CRC-32 of IEEE 802.3 (reflected polynomial 0xEDB88320, initial and final value 0xFFFFFFFF):
// the CRC of zlib, PNG and Ethernet.

// Encoders write exactly k<Kind>Size bytes to ``out`` and return that size.
std::size_t encode(const HelloPacket& p, std::uint8_t* out);
std::size_t encode(const WelcomePacket& p, std::uint8_t* out);
std::size_t encode(const MeasurementPacket& p, std::uint8_t* out);
std::size_t encode(const CommandPacket& p, std::uint8_t* out);
std::size_t encode(const ByePacket& p, std::uint8_t* out);

// The kind of a datagram of ``n`` bytes whose size, checksum, magic and version are right
// (status kOk), or why not. Decoders check the same and that the kind is theirs.
DecodeStatus check_packet(const std::uint8_t* in, std::size_t n, PacketKind& kind);
DecodeStatus decode(const std::uint8_t* in, std::size_t n, HelloPacket& p);
DecodeStatus decode(const std::uint8_t* in, std::size_t n, WelcomePacket& p);
DecodeStatus decode(const std::uint8_t* in, std::size_t n, MeasurementPacket& p);
DecodeStatus decode(const std::uint8_t* in, std::size_t n, CommandPacket& p);
DecodeStatus decode(const std::uint8_t* in, std::size_t n, ByePacket& p);

}  // namespace parasafe
