#include "comm/target_protocol.hpp"

#include <array>
#include <cmath>
#include <cstring>

namespace robotenis::comm {
namespace {

// Byte offsets (docs/target-protocol.md). Both messages share the header:
// magic (4), version (1), flags (1, reserved 0), length (2).
constexpr std::size_t kOffVersion = 4, kOffFlags = 5, kOffLength = 6, kOffSeq = 8, kOffStamp = 12;
constexpr std::size_t kHeaderBytes = 8;
// Target: then seq (4), timestamp (8), x y z (8 each), t_arrive (8), vx vy vz (8 each), crc (4).
constexpr std::size_t kOffPos = 20, kOffTArrive = 44, kOffVel = 52, kOffTargetCrc = 76;
// Ack: then seq (4), timestamp (8), verdict (1), reason (1), reserved (2), tick (8), motion time (8),
// nine counters (4 each), crc (4).
constexpr std::size_t kOffVerdict = 20, kOffReason = 21, kOffReserved = 22, kOffTick = 24, kOffMotionTime = 32,
                      kOffCounts = 40, kOffAckCrc = 76;
constexpr std::size_t kCounts = 9;
static_assert(kOffCounts + 4 * kCounts == kOffAckCrc, "the ack's layout");
static_assert(kOffTargetCrc + 4 == kTargetPacketBytes && kOffAckCrc + 4 == kTargetAckBytes, "the CRC closes both");

constexpr std::uint32_t kCrcPolynomial = 0xEDB88320U;  // 0x04C11DB7 bit-reversed
constexpr std::uint32_t kCrcInit = 0xFFFFFFFFU;        // also the final xor
constexpr unsigned kByteMask = 0xFFU;

constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256U; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) != 0 ? kCrcPolynomial ^ (c >> 1U) : c >> 1U;
    t[i] = c;
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & kByteMask);
  p[1] = static_cast<std::uint8_t>(v >> 8U);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8U * i)) & kByteMask);
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (std::size_t i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>((v >> (8U * i)) & kByteMask);
}
void put_f64(std::uint8_t* p, double v) {
  std::uint64_t bits = 0;
  static_assert(sizeof bits == sizeof v, "binary64");
  std::memcpy(&bits, &v, sizeof bits);
  put_u64(p, bits);
}
std::uint16_t get_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (unsigned{p[1]} << 8U)); }
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= std::uint32_t{p[i]} << (8U * i);
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i) v |= std::uint64_t{p[i]} << (8U * i);
  return v;
}
double get_f64(const std::uint8_t* p) {
  const std::uint64_t bits = get_u64(p);
  double v = 0.0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

void put_header(std::uint8_t* out, const std::uint8_t (&magic)[4], std::size_t length) {
  std::memcpy(out, magic, 4);
  out[kOffVersion] = kTargetProtocolVersion;
  out[kOffFlags] = 0;
  put_u16(out + kOffLength, static_cast<std::uint16_t>(length));
}

/// The framing of one message: magic, version, length, CRC, reserved flags.
DecodeError check_frame(const std::uint8_t* data, std::size_t size, const std::uint8_t (&magic)[4],
                        std::size_t length) {
  if (data == nullptr || size < 4 || std::memcmp(data, magic, 4) != 0) return DecodeError::kBadMagic;
  if (size <= kOffVersion) return DecodeError::kTruncated;
  if (data[kOffVersion] != kTargetProtocolVersion) return DecodeError::kBadVersion;
  if (size < kHeaderBytes) return DecodeError::kTruncated;
  if (get_u16(data + kOffLength) != length) return DecodeError::kBadLength;
  if (size < length) return DecodeError::kTruncated;
  if (size > length) return DecodeError::kBadLength;
  if (crc32(data, length - 4) != get_u32(data + length - 4)) return DecodeError::kBadCrc;
  if (data[kOffFlags] != 0) return DecodeError::kBadFlags;
  return DecodeError::kNone;
}

bool within(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

bool known_verdict(std::uint8_t v) { return v <= static_cast<std::uint8_t>(TargetVerdict::kMet); }

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t c = kCrcInit;
  for (std::size_t i = 0; i < size; ++i) c = kCrcTable[(c ^ data[i]) & kByteMask] ^ (c >> 8U);
  return c ^ kCrcInit;
}

const char* to_string(DecodeError e) {
  switch (e) {
    case DecodeError::kNone: return "none";
    case DecodeError::kBadMagic: return "bad magic";
    case DecodeError::kBadVersion: return "bad version";
    case DecodeError::kTruncated: return "truncated";
    case DecodeError::kBadLength: return "bad length";
    case DecodeError::kBadCrc: return "bad CRC";
    case DecodeError::kBadFlags: return "reserved byte not 0";
    case DecodeError::kInvalid: return "invalid field";
  }
  return "unknown";
}

void encode_target(const TargetPacket& p, std::uint8_t (&out)[kTargetPacketBytes]) {
  put_header(out, kTargetMagic, kTargetPacketBytes);
  put_u32(out + kOffSeq, p.seq);
  put_u64(out + kOffStamp, p.timestamp_us);
  for (Eigen::Index k = 0; k < 3; ++k) {
    const auto off = static_cast<std::size_t>(8 * k);
    put_f64(out + kOffPos + off, p.p_m[k]);
    put_f64(out + kOffVel + off, p.v_m_s[k]);
  }
  put_f64(out + kOffTArrive, p.t_arrive_s);
  put_u32(out + kOffTargetCrc, crc32(out, kOffTargetCrc));
}

bool check_fields(const TargetPacket& p) {
  for (Eigen::Index k = 0; k < 3; ++k) {
    if (!within(p.p_m[k], -kMaxAbsPosition_m, kMaxAbsPosition_m)) return false;
    if (!within(p.v_m_s[k], -kMaxAbsVelocity_m_s, kMaxAbsVelocity_m_s)) return false;
  }
  return within(p.t_arrive_s, 0.0, kMaxTArrive_s);
}

DecodeError decode_target(const std::uint8_t* data, std::size_t size, TargetPacket& out, PacketId* id) {
  const DecodeError e = check_frame(data, size, kTargetMagic, kTargetPacketBytes);
  if (e != DecodeError::kNone) return e;
  TargetPacket p;
  p.seq = get_u32(data + kOffSeq);
  p.timestamp_us = get_u64(data + kOffStamp);
  for (Eigen::Index k = 0; k < 3; ++k) {
    const auto off = static_cast<std::size_t>(8 * k);
    p.p_m[k] = get_f64(data + kOffPos + off);
    p.v_m_s[k] = get_f64(data + kOffVel + off);
  }
  p.t_arrive_s = get_f64(data + kOffTArrive);
  if (!check_fields(p)) {
    if (id != nullptr) *id = PacketId{p.seq, p.timestamp_us};
    return DecodeError::kInvalid;
  }
  out = p;
  return DecodeError::kNone;
}

TargetRequest to_request(const TargetPacket& p) {
  TargetRequest r;
  r.id = p.seq;
  r.p_m = p.p_m;
  r.t_arrive_s = p.t_arrive_s;
  r.v_m_s = p.v_m_s;
  return r;
}

const char* reason_name(std::uint8_t reason) {
  switch (reason) {
    case static_cast<std::uint8_t>(LinkRejection::kDuplicate): return "duplicate";
    case static_cast<std::uint8_t>(LinkRejection::kReordered): return "reordered";
    case static_cast<std::uint8_t>(LinkRejection::kStale): return "stale";
    default: break;
  }
  if (reason <= static_cast<std::uint8_t>(TargetRejection::kQueueFull)) {
    return to_string(static_cast<TargetRejection>(reason));
  }
  return "unknown";
}

bool known_reason(std::uint8_t reason) {
  return reason <= static_cast<std::uint8_t>(TargetRejection::kQueueFull) ||
         (reason >= static_cast<std::uint8_t>(LinkRejection::kDuplicate) &&
          reason <= static_cast<std::uint8_t>(LinkRejection::kStale));
}

void encode_ack(const TargetAck& a, std::uint8_t (&out)[kTargetAckBytes]) {
  put_header(out, kAckMagic, kTargetAckBytes);
  put_u32(out + kOffSeq, a.seq);
  put_u64(out + kOffStamp, a.timestamp_us);
  out[kOffVerdict] = static_cast<std::uint8_t>(a.verdict);
  out[kOffReason] = a.reason;
  put_u16(out + kOffReserved, 0);
  put_u64(out + kOffTick, a.tick);
  put_f64(out + kOffMotionTime, a.motion_time_s);
  const DropCounts& d = a.drops;
  const std::uint32_t counts[kCounts] = {d.received, d.malformed, d.bad_crc,   d.bad_version, d.invalid,
                                         d.stale,    d.duplicate, d.reordered, d.queue_full};
  for (std::size_t i = 0; i < kCounts; ++i) put_u32(out + kOffCounts + 4 * i, counts[i]);
  put_u32(out + kOffAckCrc, crc32(out, kOffAckCrc));
}

DecodeError decode_ack(const std::uint8_t* data, std::size_t size, TargetAck& out) {
  const DecodeError e = check_frame(data, size, kAckMagic, kTargetAckBytes);
  if (e != DecodeError::kNone) return e;
  if (get_u16(data + kOffReserved) != 0) return DecodeError::kBadFlags;
  TargetAck a;
  a.seq = get_u32(data + kOffSeq);
  a.timestamp_us = get_u64(data + kOffStamp);
  if (!known_verdict(data[kOffVerdict]) || !known_reason(data[kOffReason])) return DecodeError::kInvalid;
  a.verdict = static_cast<TargetVerdict>(data[kOffVerdict]);
  a.reason = data[kOffReason];
  a.tick = get_u64(data + kOffTick);
  a.motion_time_s = get_f64(data + kOffMotionTime);
  if (!std::isfinite(a.motion_time_s)) return DecodeError::kInvalid;
  std::uint32_t* counts[kCounts] = {&a.drops.received,    &a.drops.malformed, &a.drops.bad_crc,
                                    &a.drops.bad_version, &a.drops.invalid,   &a.drops.stale,
                                    &a.drops.duplicate,   &a.drops.reordered, &a.drops.queue_full};
  for (std::size_t i = 0; i < kCounts; ++i) *counts[i] = get_u32(data + kOffCounts + 4 * i);
  out = a;
  return DecodeError::kNone;
}

bool seq_after(std::uint32_t a, std::uint32_t b) {
  const std::uint32_t d = a - b;
  return d != 0 && d < 0x80000000U;
}

SequenceVerdict SequenceGate::check(std::uint32_t seq, std::uint64_t timestamp_us) const {
  if (!has_last_) return SequenceVerdict::kNewer;
  if (seq == last_seq_) return SequenceVerdict::kDuplicate;
  if (!seq_after(seq, last_seq_)) return SequenceVerdict::kReordered;
  if (timestamp_us <= last_timestamp_us_) return SequenceVerdict::kStale;
  return SequenceVerdict::kNewer;
}

void SequenceGate::accept(std::uint32_t seq, std::uint64_t timestamp_us) {
  has_last_ = true;
  last_seq_ = seq;
  last_timestamp_us_ = timestamp_us;
}

LinkRejection to_rejection(SequenceVerdict v) {
  switch (v) {
    case SequenceVerdict::kDuplicate: return LinkRejection::kDuplicate;
    case SequenceVerdict::kStale: return LinkRejection::kStale;
    case SequenceVerdict::kReordered:
    case SequenceVerdict::kNewer: break;
  }
  return LinkRejection::kReordered;
}

}  // namespace robotenis::comm
