#include "parasafe/protocol.hpp"

#include <array>
#include <cmath>
#include <cstring>

namespace parasafe {

namespace {

// Little-endian fields, written byte by byte: the layout does not depend on the host.
void put_u8(std::uint8_t* b, std::size_t at, std::uint8_t v) { b[at] = v; }
void put_u16(std::uint8_t* b, std::size_t at, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u32(std::uint8_t* b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* b, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_i64(std::uint8_t* b, std::size_t at, std::int64_t v) { put_u64(b, at, static_cast<std::uint64_t>(v)); }
void put_f64(std::uint8_t* b, std::size_t at, double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);  // IEEE 754 binary64
  put_u64(b, at, u);
}
void put_vec3(std::uint8_t* b, std::size_t at, const Vec3& v) {
  for (int i = 0; i < 3; ++i) put_f64(b, at + 8 * i, v[i]);
}

std::uint16_t get_u16(const std::uint8_t* b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8));
}
std::uint32_t get_u32(const std::uint8_t* b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(b[at + i]) << (8 * i);
  return v;
}
std::uint64_t get_u64(const std::uint8_t* b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(b[at + i]) << (8 * i);
  return v;
}
std::int64_t get_i64(const std::uint8_t* b, std::size_t at) { return static_cast<std::int64_t>(get_u64(b, at)); }
double get_f64(const std::uint8_t* b, std::size_t at) {
  const std::uint64_t u = get_u64(b, at);
  double v;
  std::memcpy(&v, &u, sizeof v);
  return v;
}
Vec3 get_vec3(const std::uint8_t* b, std::size_t at) {
  return Vec3(get_f64(b, at), get_f64(b, at + 8), get_f64(b, at + 16));
}

std::size_t size_of(PacketKind k) {
  switch (k) {
    case PacketKind::kHello: return kHelloSize;
    case PacketKind::kWelcome: return kWelcomeSize;
    case PacketKind::kMeasurement: return kMeasurementSize;
    case PacketKind::kCommand: return kCommandSize;
    case PacketKind::kBye: return kByeSize;
  }
  return 0;
}

// The header (24 bytes): magic, version, kind, flags, session, size, seq.
void put_header(std::uint8_t* b, PacketKind kind, std::uint8_t flags, std::uint32_t session, std::uint64_t seq) {
  put_u32(b, 0, kProtocolMagic);
  put_u16(b, 4, kProtocolVersion);
  put_u8(b, 6, static_cast<std::uint8_t>(kind));
  put_u8(b, 7, flags);
  put_u32(b, 8, session);
  put_u32(b, 12, static_cast<std::uint32_t>(size_of(kind)));
  put_u64(b, 16, seq);
}

std::size_t seal(std::uint8_t* b, PacketKind kind) {
  const std::size_t n = size_of(kind);
  put_u32(b, n - 4, crc32(b, n - 4));
  return n;
}

DecodeStatus open(const std::uint8_t* in, std::size_t n, PacketKind want) {
  PacketKind kind;
  const DecodeStatus s = check_packet(in, n, kind);
  if (s != DecodeStatus::kOk) return s;
  return kind == want ? DecodeStatus::kOk : DecodeStatus::kKind;
}

}  // namespace

DecodeStatus check_packet(const std::uint8_t* in, std::size_t n, PacketKind& kind) {
  if (n < kHeaderSize + 4 || n > kMaxPacketSize) return DecodeStatus::kSize;
  // the checksum first: a corrupted version or kind byte is a corrupted packet
  if (get_u32(in, n - 4) != crc32(in, n - 4)) return DecodeStatus::kChecksum;
  if (get_u32(in, 0) != kProtocolMagic) return DecodeStatus::kMagic;
  if (get_u16(in, 4) != kProtocolVersion) return DecodeStatus::kVersion;
  const std::uint8_t k = in[6];
  if (k < static_cast<std::uint8_t>(PacketKind::kHello) || k > static_cast<std::uint8_t>(PacketKind::kBye))
    return DecodeStatus::kKind;
  kind = static_cast<PacketKind>(k);
  if (get_u32(in, 12) != n || size_of(kind) != n) return DecodeStatus::kSize;
  return DecodeStatus::kOk;
}

std::size_t encode(const HelloPacket& p, std::uint8_t* out) {
  put_header(out, PacketKind::kHello, 0, p.session, 0);
  put_u32(out, 24, p.period_ns);
  return seal(out, PacketKind::kHello);
}

DecodeStatus decode(const std::uint8_t* in, std::size_t n, HelloPacket& p) {
  const DecodeStatus s = open(in, n, PacketKind::kHello);
  if (s != DecodeStatus::kOk) return s;
  p.session = get_u32(in, 8);
  p.period_ns = get_u32(in, 24);
  return DecodeStatus::kOk;
}

std::size_t encode(const WelcomePacket& p, std::uint8_t* out) {
  put_header(out, PacketKind::kWelcome, p.has_imu ? kFlagImu : 0, p.session, 0);
  put_u32(out, 24, p.period_ns);
  put_u32(out, 28, p.watchdog_cycles);
  put_f64(out, 32, p.torque_limit);
  put_u32(out, 40, 0);
  return seal(out, PacketKind::kWelcome);
}

DecodeStatus decode(const std::uint8_t* in, std::size_t n, WelcomePacket& p) {
  const DecodeStatus s = open(in, n, PacketKind::kWelcome);
  if (s != DecodeStatus::kOk) return s;
  p.session = get_u32(in, 8);
  p.has_imu = (in[7] & kFlagImu) != 0;
  p.period_ns = get_u32(in, 24);
  p.watchdog_cycles = get_u32(in, 28);
  p.torque_limit = get_f64(in, 32);
  return DecodeStatus::kOk;
}

std::size_t encode(const MeasurementPacket& p, std::uint8_t* out) {
  const Measurement& m = p.m;
  const std::uint8_t flags = (m.has_imu ? kFlagImu : 0) | (p.braking ? kFlagBraking : 0);
  put_header(out, PacketKind::kMeasurement, flags, p.session, static_cast<std::uint64_t>(m.seq));
  put_u64(out, 24, p.ack);
  put_f64(out, 32, m.t);
  put_i64(out, 40, p.send_ns);
  put_vec3(out, 48, m.qa);
  put_vec3(out, 72, m.qp);
  put_vec3(out, 96, m.tau);
  put_u32(out, 120, p.missed_commands);
  put_u32(out, 124, p.commands_ok);
  put_f64(out, 128, m.has_imu ? m.imu.t : 0.0);
  put_i64(out, 136, m.has_imu ? m.imu.seq : -1);
  put_vec3(out, 144, m.has_imu ? m.imu.acc : Vec3::Zero());
  put_vec3(out, 168, m.has_imu ? m.imu.gyro : Vec3::Zero());
  put_u32(out, 192, 0);
  return seal(out, PacketKind::kMeasurement);
}

DecodeStatus decode(const std::uint8_t* in, std::size_t n, MeasurementPacket& p) {
  const DecodeStatus s = open(in, n, PacketKind::kMeasurement);
  if (s != DecodeStatus::kOk) return s;
  Measurement& m = p.m;
  p.session = get_u32(in, 8);
  m.seq = static_cast<std::int64_t>(get_u64(in, 16));
  m.has_imu = (in[7] & kFlagImu) != 0;
  p.braking = (in[7] & kFlagBraking) != 0;
  p.ack = get_u64(in, 24);
  m.t = get_f64(in, 32);
  p.send_ns = get_i64(in, 40);
  m.qa = get_vec3(in, 48);
  m.qp = get_vec3(in, 72);
  m.tau = get_vec3(in, 96);
  p.missed_commands = get_u32(in, 120);
  p.commands_ok = get_u32(in, 124);
  m.imu.t = get_f64(in, 128);
  m.imu.seq = get_i64(in, 136);
  m.imu.acc = get_vec3(in, 144);
  m.imu.gyro = get_vec3(in, 168);
  return DecodeStatus::kOk;
}

std::size_t encode(const CommandPacket& p, std::uint8_t* out) {
  put_header(out, PacketKind::kCommand, p.reset ? kFlagReset : 0, p.session, p.seq);
  put_u64(out, 24, p.ack);
  put_vec3(out, 32, p.tau);
  put_u8(out, 56, static_cast<std::uint8_t>(p.mode));
  put_u8(out, 57, static_cast<std::uint8_t>(p.fault));
  put_u16(out, 58, 0);
  return seal(out, PacketKind::kCommand);
}

DecodeStatus decode(const std::uint8_t* in, std::size_t n, CommandPacket& p) {
  const DecodeStatus s = open(in, n, PacketKind::kCommand);
  if (s != DecodeStatus::kOk) return s;
  const auto mode = static_cast<std::int8_t>(in[56]);
  const auto fault = static_cast<std::int8_t>(in[57]);
  const Vec3 tau = get_vec3(in, 32);
  if (mode < static_cast<std::int8_t>(Mode::kTask) || mode > static_cast<std::int8_t>(Mode::kSafeTorqueOff) ||
      fault < static_cast<std::int8_t>(Fault::kNone) || fault > static_cast<std::int8_t>(Fault::kImuStale) ||
      !tau.allFinite())
    return DecodeStatus::kRange;
  p.session = get_u32(in, 8);
  p.reset = (in[7] & kFlagReset) != 0;
  p.seq = get_u64(in, 16);
  p.ack = get_u64(in, 24);
  p.tau = tau;
  p.mode = static_cast<Mode>(mode);
  p.fault = static_cast<Fault>(fault);
  return DecodeStatus::kOk;
}

std::size_t encode(const ByePacket& p, std::uint8_t* out) {
  put_header(out, PacketKind::kBye, 0, p.session, p.seq);
  return seal(out, PacketKind::kBye);
}

DecodeStatus decode(const std::uint8_t* in, std::size_t n, ByePacket& p) {
  const DecodeStatus s = open(in, n, PacketKind::kBye);
  if (s != DecodeStatus::kOk) return s;
  p.session = get_u32(in, 8);
  p.seq = get_u64(in, 16);
  return DecodeStatus::kOk;
}

}  // namespace parasafe
