// The target protocol (firmware/comm/target_protocol.*): the CRC against the
// standard's check value, the example packets of docs/target-protocol.md
// (their bytes built by Python's struct and zlib.crc32, not by this code),
// every decode error, the field bounds and the sequence rule with wrap-around;
// the same for the detection and its acknowledgement.
#include <cmath>
#include <cstring>
#include <limits>

#include "comm/target_protocol.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using namespace robotenis::comm;

namespace {

// seq 1000, timestamp 1234567890 us, p (0.1, -0.05, 0.8) m, t_arrive 2.5 s, v (0.5, 0, -1) m/s.
const std::uint8_t kExampleTarget[kTargetPacketBytes] = {
    0x52, 0x54, 0x54, 0x47, 0x01, 0x00, 0x50, 0x00, 0xe8, 0x03, 0x00, 0x00, 0xd2, 0x02, 0x96, 0x49,
    0x00, 0x00, 0x00, 0x00, 0x9a, 0x99, 0x99, 0x99, 0x99, 0x99, 0xb9, 0x3f, 0x9a, 0x99, 0x99, 0x99,
    0x99, 0x99, 0xa9, 0xbf, 0x9a, 0x99, 0x99, 0x99, 0x99, 0x99, 0xe9, 0x3f, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x04, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0x3f, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0xbf, 0x7f, 0xe7, 0xca, 0x1e};

// Its acknowledgement: accepted at tick 4321, motion clock 1.25 s, counters 17, 1, 2, ..., 8.
const std::uint8_t kExampleAck[kTargetAckBytes] = {
    0x52, 0x54, 0x41, 0x4b, 0x01, 0x00, 0x50, 0x00, 0xe8, 0x03, 0x00, 0x00, 0xd2, 0x02, 0x96, 0x49,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe1, 0x10, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf4, 0x3f, 0x11, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    0x02, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x04, 0x00, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00,
    0x06, 0x00, 0x00, 0x00, 0x07, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0xe2, 0x5d, 0x7a, 0x85};

TargetPacket example_packet() {
  TargetPacket p;
  p.seq = 1000;
  p.timestamp_us = 1234567890;
  p.p_m = Vec3(0.1, -0.05, 0.8);
  p.t_arrive_s = 2.5;
  p.v_m_s = Vec3(0.5, 0.0, -1.0);
  return p;
}

/// The example with byte `i` set to `v` and the CRC made right again (to reach the checks after it).
void with_byte(std::uint8_t (&b)[kTargetPacketBytes], std::size_t i, std::uint8_t v) {
  std::memcpy(b, kExampleTarget, sizeof b);
  b[i] = v;
  const std::uint32_t c = crc32(b, kTargetPacketBytes - 4);
  for (std::size_t k = 0; k < 4; ++k) b[kTargetPacketBytes - 4 + k] = static_cast<std::uint8_t>(c >> (8U * k));
}

// Detection seq 4242, timestamp 987654321 us, t_exposure 1.375 s, seen by both cameras at
// (612.25, 480.5) and (700.125, 350.0) px: struct.pack('<4sBBHIQdB3x4d12x', ...) + zlib.crc32.
const std::uint8_t kExampleDetection[kDetectionPacketBytes] = {
    0x52, 0x54, 0x44, 0x54, 0x01, 0x00, 0x50, 0x00, 0x92, 0x10, 0x00, 0x00, 0xb1, 0x68, 0xde, 0x3a,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf6, 0x3f, 0x03, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x22, 0x83, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x08, 0x7e, 0x40,
    0x00, 0x00, 0x00, 0x00, 0x00, 0xe1, 0x85, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0x75, 0x40,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xad, 0x7e, 0xc7, 0xaf};

// Its acknowledgement: accepted (in the player's inbox), answers 1 (a detection), tick 1375,
// motion clock 1.375 s, counters 1..9.
const std::uint8_t kExampleDetectionAck[kTargetAckBytes] = {
    0x52, 0x54, 0x41, 0x4b, 0x01, 0x00, 0x50, 0x00, 0x92, 0x10, 0x00, 0x00, 0xb1, 0x68, 0xde, 0x3a,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x5f, 0x05, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf6, 0x3f, 0x01, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00,
    0x03, 0x00, 0x00, 0x00, 0x04, 0x00, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 0x06, 0x00, 0x00, 0x00,
    0x07, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x09, 0x00, 0x00, 0x00, 0x79, 0x57, 0xd1, 0xa5};

DetectionPacket example_detection() {
  DetectionPacket p;
  p.seq = 4242;
  p.timestamp_us = 987654321;
  p.t_exposure_s = 1.375;
  p.seen = {true, true};
  p.px = {game::Pixel{612.25, 480.5}, game::Pixel{700.125, 350.0}};
  return p;
}

/// The example detection with byte `i` set to `v` and the CRC made right again.
void detection_with_byte(std::uint8_t (&b)[kDetectionPacketBytes], std::size_t i, std::uint8_t v) {
  std::memcpy(b, kExampleDetection, sizeof b);
  b[i] = v;
  const std::uint32_t c = crc32(b, kDetectionPacketBytes - 4);
  for (std::size_t k = 0; k < 4; ++k) b[kDetectionPacketBytes - 4 + k] = static_cast<std::uint8_t>(c >> (8U * k));
}

DecodeError decode_detection_with(const DetectionPacket& p) {
  std::uint8_t b[kDetectionPacketBytes];
  encode_detection(p, b);
  DetectionPacket out;
  return decode_detection(b, sizeof b, out);
}

DecodeError decode_with(TargetPacket p) {
  std::uint8_t b[kTargetPacketBytes];
  encode_target(p, b);
  TargetPacket out;
  return decode_target(b, sizeof b, out);
}

}  // namespace

TEST_GROUP(TargetProtocol){};

TEST(TargetProtocol, Crc32CheckValue) {
  const char* s = "123456789";
  UNSIGNED_LONGS_EQUAL(0xCBF43926U, crc32(reinterpret_cast<const std::uint8_t*>(s), 9));
  UNSIGNED_LONGS_EQUAL(0x00000000U, crc32(nullptr, 0));
}

TEST(TargetProtocol, EncodesTheDocumentedExample) {
  std::uint8_t b[kTargetPacketBytes];
  encode_target(example_packet(), b);
  MEMCMP_EQUAL(kExampleTarget, b, sizeof b);
}

TEST(TargetProtocol, DecodesTheDocumentedExample) {
  TargetPacket p;
  CHECK(decode_target(kExampleTarget, sizeof kExampleTarget, p) == DecodeError::kNone);
  UNSIGNED_LONGS_EQUAL(1000, p.seq);
  CHECK(p.timestamp_us == 1234567890U);
  DOUBLES_EQUAL(0.1, p.p_m.x(), 0.0);
  DOUBLES_EQUAL(-0.05, p.p_m.y(), 0.0);
  DOUBLES_EQUAL(0.8, p.p_m.z(), 0.0);
  DOUBLES_EQUAL(2.5, p.t_arrive_s, 0.0);
  DOUBLES_EQUAL(0.5, p.v_m_s.x(), 0.0);
  DOUBLES_EQUAL(0.0, p.v_m_s.y(), 0.0);
  DOUBLES_EQUAL(-1.0, p.v_m_s.z(), 0.0);
  const TargetRequest r = to_request(p);
  UNSIGNED_LONGS_EQUAL(1000, r.id);
  DOUBLES_EQUAL(2.5, r.t_arrive_s, 0.0);
}

TEST(TargetProtocol, AckExampleBothWays) {
  TargetAck a;
  a.seq = 1000;
  a.timestamp_us = 1234567890;
  a.verdict = TargetVerdict::kAccepted;
  a.tick = 4321;
  a.motion_time_s = 1.25;
  a.drops = {17, 1, 2, 3, 4, 5, 6, 7, 8};
  std::uint8_t b[kTargetAckBytes];
  encode_ack(a, b);
  MEMCMP_EQUAL(kExampleAck, b, sizeof b);
  TargetAck d;
  CHECK(decode_ack(kExampleAck, sizeof kExampleAck, d) == DecodeError::kNone);
  UNSIGNED_LONGS_EQUAL(1000, d.seq);
  CHECK(d.verdict == TargetVerdict::kAccepted);
  UNSIGNED_LONGS_EQUAL(0, d.reason);
  CHECK(d.tick == 4321U);
  DOUBLES_EQUAL(1.25, d.motion_time_s, 0.0);
  UNSIGNED_LONGS_EQUAL(17, d.drops.received);
  UNSIGNED_LONGS_EQUAL(4, d.drops.invalid);
  UNSIGNED_LONGS_EQUAL(8, d.drops.queue_full);
  // A target is not an ack, nor an ack a target.
  TargetPacket p;
  CHECK(decode_target(kExampleAck, sizeof kExampleAck, p) == DecodeError::kBadMagic);
  CHECK(decode_ack(kExampleTarget, sizeof kExampleTarget, d) == DecodeError::kBadMagic);
}

TEST(TargetProtocol, AckWithAnUnknownReasonOrVerdictIsInvalid) {
  TargetAck a;
  a.reason = 12;  // between TargetRejection's last and LinkRejection's first
  std::uint8_t b[kTargetAckBytes];
  encode_ack(a, b);
  TargetAck d;
  CHECK(decode_ack(b, sizeof b, d) == DecodeError::kInvalid);
  a.reason = static_cast<std::uint8_t>(LinkRejection::kStale);
  encode_ack(a, b);
  CHECK(decode_ack(b, sizeof b, d) == DecodeError::kNone);
  STRCMP_EQUAL("stale", reason_name(d.reason));
  a.verdict = static_cast<TargetVerdict>(4);
  encode_ack(a, b);
  CHECK(decode_ack(b, sizeof b, d) == DecodeError::kInvalid);
}

TEST(TargetProtocol, FramingErrorsInOrder) {
  TargetPacket p;
  CHECK(decode_target(nullptr, 0, p) == DecodeError::kBadMagic);
  CHECK(decode_target(kExampleTarget, 3, p) == DecodeError::kBadMagic);
  CHECK(decode_target(kExampleTarget, 4, p) == DecodeError::kTruncated);
  CHECK(decode_target(kExampleTarget, 7, p) == DecodeError::kTruncated);
  CHECK(decode_target(kExampleTarget, 79, p) == DecodeError::kTruncated);
  std::uint8_t longer[kTargetPacketBytes + 1] = {};
  std::memcpy(longer, kExampleTarget, kTargetPacketBytes);
  CHECK(decode_target(longer, sizeof longer, p) == DecodeError::kBadLength);
  std::uint8_t b[kTargetPacketBytes];
  with_byte(b, 0, 'X');
  CHECK(decode_target(b, sizeof b, p) == DecodeError::kBadMagic);
  with_byte(b, 4, 2);
  CHECK(decode_target(b, sizeof b, p) == DecodeError::kBadVersion);
  with_byte(b, 6, 81);
  CHECK(decode_target(b, sizeof b, p) == DecodeError::kBadLength);
  with_byte(b, 5, 1);
  CHECK(decode_target(b, sizeof b, p) == DecodeError::kBadFlags);
  // One flipped bit anywhere before the CRC, or in it, is a CRC error (beside the header's checks).
  for (std::size_t i = 8; i < kTargetPacketBytes; ++i) {
    for (unsigned bit = 0; bit < 8; ++bit) {
      std::memcpy(b, kExampleTarget, sizeof b);
      b[i] = static_cast<std::uint8_t>(b[i] ^ (1U << bit));
      CHECK_EQUAL(static_cast<int>(DecodeError::kBadCrc), static_cast<int>(decode_target(b, sizeof b, p)));
    }
  }
}

TEST(TargetProtocol, FailedDecodeLeavesTheOutputAlone) {
  TargetPacket p = example_packet();
  p.seq = 7;
  std::uint8_t b[kTargetPacketBytes];
  std::memcpy(b, kExampleTarget, sizeof b);
  b[20] ^= 1U;
  CHECK(decode_target(b, sizeof b, p) == DecodeError::kBadCrc);
  UNSIGNED_LONGS_EQUAL(7, p.seq);
}

TEST(TargetProtocol, EveryNumberIsChecked) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    for (const double bad : {nan, inf, -inf, 10.001, -10.001}) {
      TargetPacket p = example_packet();
      p.p_m[k] = bad;
      CHECK(decode_with(p) == DecodeError::kInvalid);
    }
    for (const double bad : {nan, inf, 100.01, -100.01}) {
      TargetPacket p = example_packet();
      p.v_m_s[k] = bad;
      CHECK(decode_with(p) == DecodeError::kInvalid);
    }
    TargetPacket edge = example_packet();
    edge.p_m[k] = -10.0;
    edge.v_m_s[k] = 100.0;
    CHECK(decode_with(edge) == DecodeError::kNone);
  }
  for (const double bad : {nan, inf, -0.001, 1.0e6 + 1.0}) {
    TargetPacket p = example_packet();
    p.t_arrive_s = bad;
    CHECK(decode_with(p) == DecodeError::kInvalid);
  }
  TargetPacket nan_x = example_packet();
  nan_x.p_m.x() = nan;
  std::uint8_t b[kTargetPacketBytes];
  encode_target(nan_x, b);
  TargetPacket out;
  PacketId id;
  CHECK(decode_target(b, sizeof b, out, &id) == DecodeError::kInvalid);
  UNSIGNED_LONGS_EQUAL(1000, id.seq);  // the refusal can be answered
  CHECK(id.timestamp_us == 1234567890U);
  UNSIGNED_LONGS_EQUAL(0, out.seq);  // and nothing of it is taken
  TargetPacket zero = example_packet();
  zero.t_arrive_s = 0.0;  // not in the future, but the planner says so (kNotInFuture), not the protocol
  CHECK(decode_with(zero) == DecodeError::kNone);
}

TEST(TargetProtocol, SerialNumberArithmetic) {
  CHECK(seq_after(1, 0));
  CHECK(!seq_after(0, 1));
  CHECK(!seq_after(5, 5));
  CHECK(seq_after(0, 0xFFFFFFFFU));  // wrapped
  CHECK(seq_after(10, 0xFFFFFFF0U));
  CHECK(!seq_after(0xFFFFFFF0U, 10));
  CHECK(seq_after(0x7FFFFFFFU, 0));   // 2^31 - 1 ahead
  CHECK(!seq_after(0x80000000U, 0));  // 2^31 apart: neither
  CHECK(!seq_after(0, 0x80000000U));
}

TEST(TargetProtocol, SequenceRule) {
  SequenceGate g;
  CHECK(g.check(500, 10) == SequenceVerdict::kNewer);  // no reference yet: anything
  g.accept(500, 10);
  CHECK(g.check(500, 11) == SequenceVerdict::kDuplicate);
  CHECK(g.check(499, 11) == SequenceVerdict::kReordered);
  CHECK(g.check(501, 10) == SequenceVerdict::kStale);  // newer number, timestamp not after
  CHECK(g.check(501, 9) == SequenceVerdict::kStale);
  CHECK(g.check(501, 11) == SequenceVerdict::kNewer);
  CHECK(g.check(500U + 0x80000000U, 11) == SequenceVerdict::kReordered);  // half the circle away
  // Checking does not move the reference; accepting does.
  CHECK(g.check(502, 12) == SequenceVerdict::kNewer);
  g.accept(502, 12);
  CHECK(g.check(501, 13) == SequenceVerdict::kReordered);
  g.reset();
  CHECK(g.check(1, 1) == SequenceVerdict::kNewer);
  CHECK(to_rejection(SequenceVerdict::kDuplicate) == LinkRejection::kDuplicate);
  CHECK(to_rejection(SequenceVerdict::kStale) == LinkRejection::kStale);
  CHECK(to_rejection(SequenceVerdict::kReordered) == LinkRejection::kReordered);
}

TEST(TargetProtocol, SequenceWrapsAround) {
  SequenceGate g;
  g.accept(0xFFFFFFFEU, 100);
  CHECK(g.check(0xFFFFFFFFU, 101) == SequenceVerdict::kNewer);
  g.accept(0xFFFFFFFFU, 101);
  CHECK(g.check(0, 102) == SequenceVerdict::kNewer);
  g.accept(0, 102);
  CHECK(g.check(1, 103) == SequenceVerdict::kNewer);
  CHECK(g.check(0xFFFFFFFFU, 103) == SequenceVerdict::kReordered);
}

TEST(TargetProtocol, ReasonNames) {
  STRCMP_EQUAL("duplicate", reason_name(32));
  STRCMP_EQUAL("reordered", reason_name(33));
  CHECK(known_reason(0) && known_reason(11) && !known_reason(12) && !known_reason(31) && !known_reason(35));
  STRCMP_EQUAL("unknown", reason_name(200));
  STRCMP_EQUAL(to_string(TargetRejection::kQueueFull), reason_name(11));
}

TEST_GROUP(DetectionProtocol){};

TEST(DetectionProtocol, TheDocumentedExampleBothWays) {
  std::uint8_t b[kDetectionPacketBytes];
  encode_detection(example_detection(), b);
  MEMCMP_EQUAL(kExampleDetection, b, sizeof b);
  DetectionPacket p;
  CHECK(decode_detection(kExampleDetection, sizeof kExampleDetection, p) == DecodeError::kNone);
  UNSIGNED_LONGS_EQUAL(4242, p.seq);
  CHECK(p.timestamp_us == 987654321U);
  DOUBLES_EQUAL(1.375, p.t_exposure_s, 0.0);
  CHECK(p.seen[0] && p.seen[1]);
  DOUBLES_EQUAL(612.25, p.px[0].u, 0.0);
  DOUBLES_EQUAL(480.5, p.px[0].v, 0.0);
  DOUBLES_EQUAL(700.125, p.px[1].u, 0.0);
  DOUBLES_EQUAL(350.0, p.px[1].v, 0.0);
  const game::Detection d = to_detection(p);
  UNSIGNED_LONGS_EQUAL(4242, d.frame);
  DOUBLES_EQUAL(1.375, d.t_exposure_s, 0.0);
  DOUBLES_EQUAL(350.0, d.px[1].v, 0.0);
  CHECK(message_kind(kExampleDetection, sizeof kExampleDetection) == MessageKind::kDetection);
  CHECK(message_kind(kExampleTarget, sizeof kExampleTarget) == MessageKind::kTarget);
  CHECK(message_kind(kExampleAck, sizeof kExampleAck) == MessageKind::kUnknown);
  CHECK(message_kind(kExampleDetection, 3) == MessageKind::kUnknown);
  // A detection is neither a target nor an ack.
  TargetPacket t;
  TargetAck a;
  CHECK(decode_target(kExampleDetection, sizeof kExampleDetection, t) == DecodeError::kBadMagic);
  CHECK(decode_ack(kExampleDetection, sizeof kExampleDetection, a) == DecodeError::kBadMagic);
  CHECK(decode_detection(kExampleTarget, sizeof kExampleTarget, p) == DecodeError::kBadMagic);
}

TEST(DetectionProtocol, OneCameraSeenIsItsBitAlone) {
  for (int c = 0; c < 2; ++c) {
    DetectionPacket p = example_detection();
    p.seen = {c == 0, c == 1};
    std::uint8_t b[kDetectionPacketBytes];
    encode_detection(p, b);
    UNSIGNED_LONGS_EQUAL(c == 0 ? 1U : 2U, b[28]);
    DetectionPacket d;
    CHECK(decode_detection(b, sizeof b, d) == DecodeError::kNone);
    CHECK(d.seen[0] == (c == 0) && d.seen[1] == (c == 1));
  }
  DetectionPacket none = example_detection();
  none.seen = {false, false};  // a frame where neither camera found the ball: valid, the estimator skips it
  CHECK(decode_detection_with(none) == DecodeError::kNone);
}

TEST(DetectionProtocol, TheDetectionsAckBothWays) {
  TargetAck a;
  a.answers = MessageKind::kDetection;
  a.seq = 4242;
  a.timestamp_us = 987654321;
  a.verdict = TargetVerdict::kAccepted;
  a.tick = 1375;
  a.motion_time_s = 1.375;
  a.drops = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  std::uint8_t b[kTargetAckBytes];
  encode_ack(a, b);
  MEMCMP_EQUAL(kExampleDetectionAck, b, sizeof b);
  TargetAck d;
  CHECK(decode_ack(kExampleDetectionAck, sizeof kExampleDetectionAck, d) == DecodeError::kNone);
  CHECK(d.answers == MessageKind::kDetection);
  UNSIGNED_LONGS_EQUAL(4242, d.seq);
  DOUBLES_EQUAL(1.375, d.motion_time_s, 0.0);
  UNSIGNED_LONGS_EQUAL(9, d.drops.queue_full);
  CHECK(decode_ack(kExampleAck, sizeof kExampleAck, d) == DecodeError::kNone);
  CHECK(d.answers == MessageKind::kTarget);
  // Byte 22 names the message answered (0, 1); byte 23 is reserved.
  std::uint8_t bad[kTargetAckBytes];
  std::memcpy(bad, kExampleDetectionAck, sizeof bad);
  bad[22] = 2;
  std::uint32_t c = crc32(bad, kTargetAckBytes - 4);
  for (std::size_t k = 0; k < 4; ++k) bad[kTargetAckBytes - 4 + k] = static_cast<std::uint8_t>(c >> (8U * k));
  CHECK(decode_ack(bad, sizeof bad, d) == DecodeError::kInvalid);
  std::memcpy(bad, kExampleDetectionAck, sizeof bad);
  bad[23] = 1;
  c = crc32(bad, kTargetAckBytes - 4);
  for (std::size_t k = 0; k < 4; ++k) bad[kTargetAckBytes - 4 + k] = static_cast<std::uint8_t>(c >> (8U * k));
  CHECK(decode_ack(bad, sizeof bad, d) == DecodeError::kBadFlags);
}

TEST(DetectionProtocol, FramingAndReservedBytes) {
  DetectionPacket p;
  CHECK(decode_detection(nullptr, 0, p) == DecodeError::kBadMagic);
  CHECK(decode_detection(kExampleDetection, 4, p) == DecodeError::kTruncated);
  CHECK(decode_detection(kExampleDetection, 79, p) == DecodeError::kTruncated);
  std::uint8_t longer[kDetectionPacketBytes + 1] = {};
  std::memcpy(longer, kExampleDetection, kDetectionPacketBytes);
  CHECK(decode_detection(longer, sizeof longer, p) == DecodeError::kBadLength);
  std::uint8_t b[kDetectionPacketBytes];
  detection_with_byte(b, 4, 2);
  CHECK(decode_detection(b, sizeof b, p) == DecodeError::kBadVersion);
  detection_with_byte(b, 5, 1);
  CHECK(decode_detection(b, sizeof b, p) == DecodeError::kBadFlags);
  // The three bytes after `seen` and the twelve before the CRC are reserved.
  for (const std::size_t i : {29U, 30U, 31U, 64U, 70U, 75U}) {
    detection_with_byte(b, i, 0x10);
    CHECK_EQUAL(static_cast<int>(DecodeError::kBadFlags), static_cast<int>(decode_detection(b, sizeof b, p)));
  }
  // `seen` has two bits: any other is an invalid field, answered.
  detection_with_byte(b, 28, 4);
  PacketId id;
  CHECK(decode_detection(b, sizeof b, p, &id) == DecodeError::kInvalid);
  UNSIGNED_LONGS_EQUAL(4242, id.seq);
  UNSIGNED_LONGS_EQUAL(0, p.seq);  // nothing of it taken
  for (std::size_t i = 8; i < kDetectionPacketBytes; ++i) {
    std::memcpy(b, kExampleDetection, sizeof b);
    b[i] = static_cast<std::uint8_t>(b[i] ^ 0x01U);
    CHECK_EQUAL(static_cast<int>(DecodeError::kBadCrc), static_cast<int>(decode_detection(b, sizeof b, p)));
  }
}

TEST(DetectionProtocol, EveryNumberIsChecked) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < 2; ++c) {
    for (const double bad : {nan, inf, -inf, 1.0e5 + 1.0, -1.0e5 - 1.0}) {
      DetectionPacket u = example_detection();
      u.px[c].u = bad;
      CHECK(decode_detection_with(u) == DecodeError::kInvalid);
      DetectionPacket v = example_detection();
      v.px[c].v = bad;
      v.seen[c] = false;  // a camera that did not see the ball still sends numbers, not garbage
      CHECK(decode_detection_with(v) == DecodeError::kInvalid);
    }
    DetectionPacket edge = example_detection();
    edge.px[c] = game::Pixel{-1.0e5, 1.0e5};
    CHECK(decode_detection_with(edge) == DecodeError::kNone);
  }
  for (const double bad : {nan, inf, -0.001, 1.0e6 + 1.0}) {
    DetectionPacket p = example_detection();
    p.t_exposure_s = bad;
    CHECK(decode_detection_with(p) == DecodeError::kInvalid);
  }
}
