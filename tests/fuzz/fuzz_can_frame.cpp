// CAN frames and the CANopen codec (drivers/can/can_frame.*, drivers/canopen/codec.*).
// One arbitrary frame (id, format, dlc, data) through every decoder. Properties:
//   - the on-wire length lies between the unstuffed length and the worst case
//     that the bus-capacity check uses;
//   - a frame that a decoder accepts is re-encoded to the same bytes (NMT,
//     heartbeat, EMCY, RPDO1, TPDO1, SYNC), or, for SDO, to a frame that
//     decodes to the same message;
//   - a decoder accepts only the standard data frames of its COB-ID range,
//     in agreement with classify();
//   - values encoded from arbitrary fields decode to the same fields.
#include <cstring>

#include "drivers/can/can_frame.hpp"
#include "drivers/can/can_wire.hpp"
#include "drivers/canopen/codec.hpp"
#include "fuzz_check.hpp"

namespace {

using robotenis::Status;
using robotenis::can::Frame;
namespace co = robotenis::canopen;

bool same_bytes(const Frame& a, const Frame& b) {
  if (a.id != b.id || a.extended != b.extended || a.remote != b.remote || a.dlc != b.dlc) return false;
  return std::memcmp(a.data.data(), b.data.data(), a.dlc) == 0;
}

bool same_sdo(const co::SdoMessage& a, const co::SdoMessage& b) {
  return a.kind == b.kind && a.index == b.index && a.subindex == b.subindex && a.value == b.value && a.size == b.size &&
         a.abort_code == b.abort_code;
}

void check_wire(const Frame& f) {
  const std::uint32_t bits = robotenis::can::frame_bits_on_wire(f);
  const std::uint32_t plain =
      static_cast<std::uint32_t>(robotenis::can::wire::region_bits(f).size + robotenis::can::wire::kFixedTailBits);
  FUZZ_CHECK(bits >= plain && bits <= robotenis::can::frame_bits_on_wire_worst_case(f), "%u bits, %u plain", bits,
             plain);
}

void check_fixed_decoders(const Frame& f) {
  std::uint8_t node = 0;
  const co::CobId c = co::classify(f.id);
  co::NmtCommand cmd{};
  if (co::decode_nmt(f, cmd, node) == Status::kOk) {
    FUZZ_CHECK(same_bytes(f, co::encode_nmt(cmd, node)) && c.kind == co::FrameKind::kNmt, "NMT round trip");
  }
  if (co::decode_sync(f) == Status::kOk) FUZZ_CHECK(same_bytes(f, co::encode_sync()), "SYNC round trip");
  co::NmtState st{};
  if (co::decode_heartbeat(f, node, st) == Status::kOk) {
    FUZZ_CHECK(same_bytes(f, co::encode_heartbeat(node, st)) && c.kind == co::FrameKind::kHeartbeat && c.node == node,
               "heartbeat round trip");
  }
  co::Emcy e;
  if (co::decode_emcy(f, node, e) == Status::kOk) {
    FUZZ_CHECK(same_bytes(f, co::encode_emcy(node, e)) && c.kind == co::FrameKind::kEmcy, "EMCY round trip");
  }
  co::Rpdo1 r;
  if (co::decode_rpdo1(f, node, r) == Status::kOk) {
    FUZZ_CHECK(same_bytes(f, co::encode_rpdo1(node, r)) && c.kind == co::FrameKind::kRpdo1, "RPDO1 round trip");
  }
  co::Tpdo1 t;
  if (co::decode_tpdo1(f, node, t) == Status::kOk) {
    FUZZ_CHECK(same_bytes(f, co::encode_tpdo1(node, t)) && c.kind == co::FrameKind::kTpdo1, "TPDO1 round trip");
  }
}

void check_sdo_decoders(const Frame& f) {
  std::uint8_t node = 0;
  co::SdoMessage m;
  if (co::decode_sdo_request(f, node, m) == Status::kOk) {
    FUZZ_CHECK(!f.extended && !f.remote && f.dlc == 8 && co::classify(f.id).kind == co::FrameKind::kSdoRequest, "%s",
               "");
    Frame again;
    if (co::encode_sdo_request(node, m, again) == Status::kOk) {
      co::SdoMessage m2;
      std::uint8_t node2 = 0;
      FUZZ_CHECK(co::decode_sdo_request(again, node2, m2) == Status::kOk && node2 == node && same_sdo(m, m2),
                 "SDO request round trip");
    } else {
      FUZZ_CHECK(m.kind == co::SdoKind::kUnsupported, "a decoded SDO request cannot be encoded again");
    }
  }
  if (co::decode_sdo_response(f, node, m) == Status::kOk) {
    FUZZ_CHECK(co::classify(f.id).kind == co::FrameKind::kSdoResponse, "%s", "");
    Frame again;
    if (co::encode_sdo_response(node, m, again) == Status::kOk) {
      co::SdoMessage m2;
      std::uint8_t node2 = 0;
      FUZZ_CHECK(co::decode_sdo_response(again, node2, m2) == Status::kOk && node2 == node && same_sdo(m, m2),
                 "SDO response round trip");
    } else {
      FUZZ_CHECK(m.kind == co::SdoKind::kUnsupported, "a decoded SDO response cannot be encoded again");
    }
  }
}

/// Fields -> frame -> fields, for the drives' node ids.
void check_encoders(robotenis::fuzz::FuzzInput& in) {
  const std::uint8_t node = static_cast<std::uint8_t>(1 + in.u8() % co::kMaxNodeId);
  std::uint8_t back = 0;
  co::Rpdo1 r{in.u16(), static_cast<std::int32_t>(in.u32())};
  co::Rpdo1 r2;
  FUZZ_CHECK(co::decode_rpdo1(co::encode_rpdo1(node, r), back, r2) == Status::kOk && back == node &&
                 r2.controlword == r.controlword && r2.target_velocity_counts_s == r.target_velocity_counts_s,
             "RPDO1 fields");
  co::Tpdo1 t{in.u16(), static_cast<std::int32_t>(in.u32())};
  co::Tpdo1 t2;
  FUZZ_CHECK(co::decode_tpdo1(co::encode_tpdo1(node, t), back, t2) == Status::kOk && back == node &&
                 t2.statusword == t.statusword && t2.position_counts == t.position_counts,
             "TPDO1 fields");
  co::SdoMessage m;
  m.kind = in.boolean() ? co::SdoKind::kUploadResponse : co::SdoKind::kDownloadRequest;
  m.index = in.u16();
  m.subindex = in.u8();
  m.size = static_cast<std::uint8_t>(1 + in.u8() % 4);
  m.value = in.u32() & co::sdo_value_mask(m.size);
  Frame f;
  co::SdoMessage m2;
  const bool request = m.kind == co::SdoKind::kDownloadRequest;
  FUZZ_CHECK((request ? co::encode_sdo_request(node, m, f) : co::encode_sdo_response(node, m, f)) == Status::kOk, "%s",
             "");
  FUZZ_CHECK((request ? co::decode_sdo_request(f, back, m2) : co::decode_sdo_response(f, back, m2)) == Status::kOk &&
                 back == node && same_sdo(m, m2),
             "SDO fields");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  robotenis::fuzz::FuzzInput in(data, size);
  Frame f;
  const std::uint8_t flags = in.u8();
  f.extended = (flags & 1U) != 0;
  f.remote = (flags & 2U) != 0;
  // Mostly standard ids near the predefined set; sometimes any 32-bit value.
  f.id = (flags & 4U) != 0 ? in.u32() : (in.u16() & 0x7FFU);
  f.dlc = static_cast<std::uint8_t>((flags & 8U) != 0 ? in.u8() : in.u8() % 9U);
  for (auto& b : f.data) b = in.u8();
  check_wire(f);
  check_fixed_decoders(f);
  check_sdo_decoders(f);
  check_encoders(in);
  return 0;
}
