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
// Detection: then seq (4), timestamp (8), t_exposure (8), seen (1), reserved (3), u1 v1 u2 v2 (8 each),
// reserved (12), crc (4).
constexpr std::size_t kOffTExposure = 20, kOffSeen = 28, kOffSeenReserved = 29, kOffPixels = 32,
                      kOffDetectionReserved = 64, kOffDetectionCrc = 76;
constexpr unsigned kSeenBits = 0x3U;  // bit 0 camera 1, bit 1 camera 2
// Ack: then seq (4), timestamp (8), verdict (1), reason (1), answers (1), reserved (1), tick (8),
// motion time (8), nine counters (4 each), crc (4).
constexpr std::size_t kOffVerdict = 20, kOffReason = 21, kOffAnswers = 22, kOffReserved = 23, kOffTick = 24,
                      kOffMotionTime = 32, kOffCounts = 40, kOffAckCrc = 76;
constexpr std::size_t kCounts = 9;
static_assert(kOffCounts + 4 * kCounts == kOffAckCrc, "the ack's layout");
static_assert(kOffDetectionReserved == kOffPixels + std::size_t{32}, "the detection's layout");
static_assert(kOffTargetCrc + 4 == kTargetPacketBytes && kOffAckCrc + 4 == kTargetAckBytes &&
                  kOffDetectionCrc + 4 == kDetectionPacketBytes,
              "the CRC closes every message");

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

bool all_zero(const std::uint8_t* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    if (p[i] != 0) return false;
  }
  return true;
}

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

void encode_detection(const DetectionPacket& p, std::uint8_t (&out)[kDetectionPacketBytes]) {
  std::memset(out, 0, sizeof out);
  put_header(out, kDetectionMagic, kDetectionPacketBytes);
  put_u32(out + kOffSeq, p.seq);
  put_u64(out + kOffStamp, p.timestamp_us);
  put_f64(out + kOffTExposure, p.t_exposure_s);
  out[kOffSeen] = static_cast<std::uint8_t>((p.seen[0] ? 1U : 0U) | (p.seen[1] ? 2U : 0U));
  for (std::size_t c = 0; c < 2; ++c) {
    put_f64(out + kOffPixels + 16 * c, p.px[c].u);
    put_f64(out + kOffPixels + 16 * c + 8, p.px[c].v);
  }
  put_u32(out + kOffDetectionCrc, crc32(out, kOffDetectionCrc));
}

bool check_fields(const DetectionPacket& p) {
  for (const game::Pixel& px : p.px) {
    if (!within(px.u, -kMaxAbsPixel_px, kMaxAbsPixel_px) || !within(px.v, -kMaxAbsPixel_px, kMaxAbsPixel_px)) {
      return false;
    }
  }
  return within(p.t_exposure_s, 0.0, kMaxTArrive_s);
}

DecodeError decode_detection(const std::uint8_t* data, std::size_t size, DetectionPacket& out, PacketId* id) {
  const DecodeError e = check_frame(data, size, kDetectionMagic, kDetectionPacketBytes);
  if (e != DecodeError::kNone) return e;
  if (!all_zero(data + kOffSeenReserved, kOffPixels - kOffSeenReserved) ||
      !all_zero(data + kOffDetectionReserved, kOffDetectionCrc - kOffDetectionReserved)) {
    return DecodeError::kBadFlags;
  }
  DetectionPacket p;
  p.seq = get_u32(data + kOffSeq);
  p.timestamp_us = get_u64(data + kOffStamp);
  p.t_exposure_s = get_f64(data + kOffTExposure);
  const unsigned seen = data[kOffSeen];
  p.seen = {(seen & 1U) != 0, (seen & 2U) != 0};
  for (std::size_t c = 0; c < 2; ++c) {
    p.px[c].u = get_f64(data + kOffPixels + 16 * c);
    p.px[c].v = get_f64(data + kOffPixels + 16 * c + 8);
  }
  if ((seen & ~kSeenBits) != 0 || !check_fields(p)) {
    if (id != nullptr) *id = PacketId{p.seq, p.timestamp_us};
    return DecodeError::kInvalid;
  }
  out = p;
  return DecodeError::kNone;
}

game::Detection to_detection(const DetectionPacket& p) {
  game::Detection d;
  d.frame = p.seq;
  d.t_exposure_s = p.t_exposure_s;
  d.seen = p.seen;
  d.px = p.px;
  return d;
}

MessageKind message_kind(const std::uint8_t* data, std::size_t size) {
  if (data == nullptr || size < 4) return MessageKind::kUnknown;
  if (std::memcmp(data, kTargetMagic, 4) == 0) return MessageKind::kTarget;
  if (std::memcmp(data, kDetectionMagic, 4) == 0) return MessageKind::kDetection;
  return MessageKind::kUnknown;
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
  out[kOffAnswers] = static_cast<std::uint8_t>(a.answers);
  out[kOffReserved] = 0;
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
  if (data[kOffReserved] != 0) return DecodeError::kBadFlags;
  TargetAck a;
  a.seq = get_u32(data + kOffSeq);
  a.timestamp_us = get_u64(data + kOffStamp);
  if (!known_verdict(data[kOffVerdict]) || !known_reason(data[kOffReason])) return DecodeError::kInvalid;
  const std::uint8_t answers = data[kOffAnswers];
  if (answers != static_cast<std::uint8_t>(MessageKind::kTarget) &&
      answers != static_cast<std::uint8_t>(MessageKind::kDetection)) {
    return DecodeError::kInvalid;
  }
  a.answers = static_cast<MessageKind>(answers);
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
