// The target protocol (firmware/comm/target_protocol.*). The input bytes are
// one datagram, decoded as a target, a detection and an acknowledgement; then the same
// bytes read as fields (any bit pattern, NaN and infinities included) and as a
// stream of sequence numbers. Properties:
//   - a datagram that decodes re-encodes to the same bytes, and its fields
//     pass check_fields() (a target, a detection) or are known codes and a
//     finite clock (an ack);
//   - fields encoded decode to the same bits when check_fields() holds, and to
//     kInvalid (never a packet) when it does not;
//   - the sequence rule calls newer only a number after the last accepted one
//     with a later timestamp, and duplicate / reordered / stale only what they say;
//   - nothing reads outside the datagram (the replay and libFuzzer hand the
//     harness a buffer of exactly the input's size; AddressSanitizer in make fuzz).
#include <cstring>

#include "comm/target_protocol.hpp"
#include "fuzz_check.hpp"

namespace {

namespace comm = robotenis::comm;

double any_double(robotenis::fuzz::FuzzInput& in) {
  const std::uint64_t bits = in.u32() | (std::uint64_t{in.u32()} << 32U);
  double v = 0.0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

void check_decoders(const std::uint8_t* data, std::size_t size) {
  comm::TargetPacket p;
  if (comm::decode_target(data, size, p) == comm::DecodeError::kNone) {
    FUZZ_CHECK(size == comm::kTargetPacketBytes, "decoded a %zu-byte target", size);
    FUZZ_CHECK(comm::check_fields(p), "seq %u decoded with fields out of bounds", p.seq);
    std::uint8_t again[comm::kTargetPacketBytes];
    comm::encode_target(p, again);
    FUZZ_CHECK(std::memcmp(again, data, size) == 0, "seq %u does not re-encode to its bytes", p.seq);
  }
  comm::DetectionPacket det;
  if (comm::decode_detection(data, size, det) == comm::DecodeError::kNone) {
    FUZZ_CHECK(size == comm::kDetectionPacketBytes, "decoded a %zu-byte detection", size);
    FUZZ_CHECK(comm::check_fields(det), "detection %u decoded with fields out of bounds", det.seq);
    FUZZ_CHECK(comm::message_kind(data, size) == comm::MessageKind::kDetection, "a detection of another kind");
    std::uint8_t again[comm::kDetectionPacketBytes];
    comm::encode_detection(det, again);
    FUZZ_CHECK(std::memcmp(again, data, size) == 0, "detection %u does not re-encode to its bytes", det.seq);
  }
  comm::TargetAck a;
  if (comm::decode_ack(data, size, a) == comm::DecodeError::kNone) {
    FUZZ_CHECK(size == comm::kTargetAckBytes, "decoded a %zu-byte ack", size);
    FUZZ_CHECK(comm::known_reason(a.reason) && static_cast<unsigned>(a.verdict) <= 3U, "ack with unknown codes");
    std::uint8_t again[comm::kTargetAckBytes];
    comm::encode_ack(a, again);
    FUZZ_CHECK(std::memcmp(again, data, size) == 0, "ack %u does not re-encode to its bytes", a.seq);
  }
}

std::uint64_t bits_of(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}
bool same_bits(double a, double b) { return bits_of(a) == bits_of(b); }

void check_fields_round_trip(robotenis::fuzz::FuzzInput& in) {
  comm::TargetPacket p;
  p.seq = in.u32();
  p.timestamp_us = in.u32() | (std::uint64_t{in.u32()} << 32U);
  for (int k = 0; k < 3; ++k) p.p_m[k] = any_double(in);
  p.t_arrive_s = any_double(in);
  for (int k = 0; k < 3; ++k) p.v_m_s[k] = any_double(in);
  std::uint8_t b[comm::kTargetPacketBytes];
  comm::encode_target(p, b);
  comm::TargetPacket d;
  const comm::DecodeError e = comm::decode_target(b, sizeof b, d);
  if (!comm::check_fields(p)) {
    FUZZ_CHECK(e == comm::DecodeError::kInvalid, "fields out of bounds decoded as '%s'", comm::to_string(e));
    return;
  }
  FUZZ_CHECK(e == comm::DecodeError::kNone, "good fields decoded as '%s'", comm::to_string(e));
  bool same = d.seq == p.seq && d.timestamp_us == p.timestamp_us && same_bits(d.t_arrive_s, p.t_arrive_s);
  for (int k = 0; k < 3; ++k) same = same && same_bits(d.p_m[k], p.p_m[k]) && same_bits(d.v_m_s[k], p.v_m_s[k]);
  FUZZ_CHECK(same, "seq %u: fields changed on the way", p.seq);
}

void check_detection_round_trip(robotenis::fuzz::FuzzInput& in) {
  comm::DetectionPacket p;
  p.seq = in.u32();
  p.timestamp_us = in.u32() | (std::uint64_t{in.u32()} << 32U);
  p.t_exposure_s = any_double(in);
  const std::uint8_t seen = in.u8();
  p.seen = {(seen & 1U) != 0, (seen & 2U) != 0};
  for (robotenis::game::Pixel& px : p.px) {
    px.u = any_double(in);
    px.v = any_double(in);
  }
  std::uint8_t b[comm::kDetectionPacketBytes];
  comm::encode_detection(p, b);
  comm::DetectionPacket d;
  const comm::DecodeError e = comm::decode_detection(b, sizeof b, d);
  if (!comm::check_fields(p)) {
    FUZZ_CHECK(e == comm::DecodeError::kInvalid, "detection fields out of bounds decoded as '%s'", comm::to_string(e));
    return;
  }
  FUZZ_CHECK(e == comm::DecodeError::kNone, "good detection fields decoded as '%s'", comm::to_string(e));
  bool same = d.seq == p.seq && d.timestamp_us == p.timestamp_us && same_bits(d.t_exposure_s, p.t_exposure_s) &&
              d.seen == p.seen;
  for (std::size_t c = 0; c < 2; ++c) {
    same = same && same_bits(d.px[c].u, p.px[c].u) && same_bits(d.px[c].v, p.px[c].v);
  }
  FUZZ_CHECK(same, "detection %u: fields changed on the way", p.seq);
}

void check_sequence_rule(robotenis::fuzz::FuzzInput& in) {
  comm::SequenceGate g;
  std::uint32_t last = 0;
  std::uint64_t last_stamp = 0;
  bool has = false;
  while (!in.empty()) {
    // Mostly small steps around the last number, sometimes anywhere.
    const std::uint8_t how = in.u8();
    const std::uint32_t seq = (how & 1U) != 0 ? in.u32() : last + static_cast<std::uint32_t>(in.u8()) - 128U;
    const std::uint64_t stamp = (how & 2U) != 0 ? in.u32() : last_stamp + in.u8() - 64U;
    const comm::SequenceVerdict v = g.check(seq, stamp);
    const std::uint32_t d = seq - last;
    if (!has) {
      FUZZ_CHECK(v == comm::SequenceVerdict::kNewer, "first packet not newer");
    } else if (d == 0) {
      FUZZ_CHECK(v == comm::SequenceVerdict::kDuplicate, "same number %u not a duplicate", seq);
    } else if (d >= 0x80000000U) {
      FUZZ_CHECK(v == comm::SequenceVerdict::kReordered, "%u before %u not reordered", seq, last);
    } else if (stamp <= last_stamp) {
      FUZZ_CHECK(v == comm::SequenceVerdict::kStale, "%u with an old timestamp not stale", seq);
    } else {
      FUZZ_CHECK(v == comm::SequenceVerdict::kNewer, "%u after %u not newer", seq, last);
    }
    if (v == comm::SequenceVerdict::kNewer && (how & 4U) == 0) {
      g.accept(seq, stamp);
      last = seq;
      last_stamp = stamp;
      has = true;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check_decoders(data, size);
  robotenis::fuzz::FuzzInput fields(data, size);
  check_fields_round_trip(fields);
  robotenis::fuzz::FuzzInput detection_fields(data, size);
  check_detection_round_trip(detection_fields);
  robotenis::fuzz::FuzzInput seqs(data, size);
  check_sequence_rule(seqs);
  return 0;
}
