#include "drivers/canopen/codec.hpp"

namespace robotenis::canopen {
namespace {

void put_u16(can::Frame& f, std::size_t at, std::uint16_t v) {
  f.data[at] = static_cast<std::uint8_t>(v & 0xFFU);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}

void put_u32(can::Frame& f, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) {
    f.data[at + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFU);
  }
}

std::uint16_t get_u16(const can::Frame& f, std::size_t at) {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}

std::uint32_t get_u32(const can::Frame& f, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    v |= std::uint32_t{f.data[at + i]} << (8 * i);
  }
  return v;
}

// Two's complement without implementation-defined conversions.
std::int32_t to_i32(std::uint32_t v) {
  return v < 0x80000000U ? static_cast<std::int32_t>(v)
                         : -static_cast<std::int32_t>(~v) - 1;
}

can::Frame make(std::uint32_t id, std::uint8_t dlc) {
  can::Frame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

// A standard data frame with an id in [base + 1, base + 127] and this DLC.
bool node_frame(const can::Frame& f, std::uint32_t base, std::uint8_t dlc, std::uint8_t& node) {
  if (f.extended || f.remote || f.dlc != dlc || f.id <= base || f.id > base + kMaxNodeId) {
    return false;
  }
  node = static_cast<std::uint8_t>(f.id - base);
  return true;
}

bool valid_node(std::uint8_t node) { return node >= 1 && node <= kMaxNodeId; }

bool valid_nmt_state(std::uint8_t s) {
  return s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F;
}

void put_multiplexer(can::Frame& f, const SdoMessage& m) {
  put_u16(f, 1, m.index);
  f.data[3] = m.subindex;
}

void get_multiplexer(const can::Frame& f, SdoMessage& m) {
  m.index = get_u16(f, 1);
  m.subindex = f.data[3];
}

}  // namespace

CobId classify(std::uint32_t id) {
  if (id > 0x7FFU) {
    return {};
  }
  if (id == kCobNmt) {
    return {FrameKind::kNmt, 0};
  }
  if (id == kCobSync) {
    return {FrameKind::kSync, 0};
  }
  const std::uint32_t fn = id & 0x780U;
  const auto node = static_cast<std::uint8_t>(id & 0x7FU);
  if (node == 0) {
    return {};
  }
  switch (fn) {
    case kCobEmcyBase: return {FrameKind::kEmcy, node};
    case kCobTpdo1Base: return {FrameKind::kTpdo1, node};
    case kCobRpdo1Base: return {FrameKind::kRpdo1, node};
    case kCobSdoResponseBase: return {FrameKind::kSdoResponse, node};
    case kCobSdoRequestBase: return {FrameKind::kSdoRequest, node};
    case kCobHeartbeatBase: return {FrameKind::kHeartbeat, node};
    default: return {};
  }
}

const char* to_string(NmtState s) {
  switch (s) {
    case NmtState::kBootUp: return "boot-up";
    case NmtState::kStopped: return "stopped";
    case NmtState::kOperational: return "operational";
    case NmtState::kPreOperational: return "pre-operational";
  }
  return "unknown NMT state";
}

can::Frame encode_nmt(NmtCommand cmd, std::uint8_t node) {
  can::Frame f = make(kCobNmt, 2);
  f.data[0] = static_cast<std::uint8_t>(cmd);
  f.data[1] = node;
  return f;
}

Status decode_nmt(const can::Frame& f, NmtCommand& cmd, std::uint8_t& node) {
  if (f.extended || f.remote || f.id != kCobNmt || f.dlc != 2 || f.data[1] > kMaxNodeId) {
    return Status::kMalformed;
  }
  switch (f.data[0]) {
    case 0x01: case 0x02: case 0x80: case 0x81: case 0x82:
      cmd = static_cast<NmtCommand>(f.data[0]);
      node = f.data[1];
      return Status::kOk;
    default:
      return Status::kMalformed;
  }
}

can::Frame encode_sync() { return make(kCobSync, 0); }

Status decode_sync(const can::Frame& f) {
  return (!f.extended && !f.remote && f.id == kCobSync && f.dlc == 0) ? Status::kOk : Status::kMalformed;
}

can::Frame encode_heartbeat(std::uint8_t node, NmtState state) {
  can::Frame f = make(kCobHeartbeatBase + node, 1);
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

Status decode_heartbeat(const can::Frame& f, std::uint8_t& node, NmtState& state) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobHeartbeatBase, 1, n) || !valid_nmt_state(f.data[0])) {
    return Status::kMalformed;
  }
  node = n;
  state = static_cast<NmtState>(f.data[0]);
  return Status::kOk;
}

can::Frame encode_emcy(std::uint8_t node, const Emcy& e) {
  can::Frame f = make(kCobEmcyBase + node, 8);
  put_u16(f, 0, e.error_code);
  f.data[2] = e.error_register;
  for (std::size_t i = 0; i < e.vendor.size(); ++i) {
    f.data[3 + i] = e.vendor[i];
  }
  return f;
}

Status decode_emcy(const can::Frame& f, std::uint8_t& node, Emcy& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobEmcyBase, 8, n)) {
    return Status::kMalformed;
  }
  node = n;
  out.error_code = get_u16(f, 0);
  out.error_register = f.data[2];
  for (std::size_t i = 0; i < out.vendor.size(); ++i) {
    out.vendor[i] = f.data[3 + i];
  }
  return Status::kOk;
}

can::Frame encode_rpdo1(std::uint8_t node, const Rpdo1& p) {
  can::Frame f = make(kCobRpdo1Base + node, kRpdo1Dlc);
  put_u16(f, 0, p.controlword);
  put_u32(f, 2, static_cast<std::uint32_t>(p.target_velocity_counts_s));
  return f;
}

Status decode_rpdo1(const can::Frame& f, std::uint8_t& node, Rpdo1& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobRpdo1Base, kRpdo1Dlc, n)) {
    return Status::kMalformed;
  }
  node = n;
  out.controlword = get_u16(f, 0);
  out.target_velocity_counts_s = to_i32(get_u32(f, 2));
  return Status::kOk;
}

can::Frame encode_tpdo1(std::uint8_t node, const Tpdo1& p) {
  can::Frame f = make(kCobTpdo1Base + node, kTpdo1Dlc);
  put_u16(f, 0, p.statusword);
  put_u32(f, 2, static_cast<std::uint32_t>(p.position_counts));
  return f;
}

Status decode_tpdo1(const can::Frame& f, std::uint8_t& node, Tpdo1& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobTpdo1Base, kTpdo1Dlc, n)) {
    return Status::kMalformed;
  }
  node = n;
  out.statusword = get_u16(f, 0);
  out.position_counts = to_i32(get_u32(f, 2));
  return Status::kOk;
}

// Command specifiers, CiA 301 section 7.2.4.3: the top three bits say the
// service; for initiate download / upload, bits 3..2 = n (bytes not used),
// bit 1 = e (expedited), bit 0 = s (size indicated).
namespace {

// An expedited transfer's data: the command byte `base` with n (4 - size,
// the bytes that hold no data) in bits 3..2, then the multiplexer and the value.
Status put_expedited(can::Frame& f, std::uint8_t base, const SdoMessage& m) {
  if (m.size < 1 || m.size > 4) {
    return Status::kInvalidArgument;
  }
  f.data[0] = static_cast<std::uint8_t>(base | ((4U - m.size) << 2));
  put_multiplexer(f, m);
  put_u32(f, 4, m.size == 4 ? m.value : (m.value & ((1U << (8U * m.size)) - 1U)));
  return Status::kOk;
}

void put_abort(can::Frame& f, const SdoMessage& m) {
  f.data[0] = 0x80;
  put_multiplexer(f, m);
  put_u32(f, 4, m.abort_code);
}

}  // namespace

Status encode_sdo_request(std::uint8_t node, const SdoMessage& m, can::Frame& out) {
  if (!valid_node(node)) {
    return Status::kInvalidArgument;
  }
  can::Frame f = make(kCobSdoRequestBase + node, 8);
  switch (m.kind) {
    case SdoKind::kDownloadRequest:
      ROBOTENIS_TRY(put_expedited(f, 0x23, m));
      break;
    case SdoKind::kUploadRequest:
      f.data[0] = 0x40;
      put_multiplexer(f, m);
      break;
    case SdoKind::kAbort:
      put_abort(f, m);
      break;
    default:
      return Status::kInvalidArgument;
  }
  out = f;
  return Status::kOk;
}

Status encode_sdo_response(std::uint8_t node, const SdoMessage& m, can::Frame& out) {
  if (!valid_node(node)) {
    return Status::kInvalidArgument;
  }
  can::Frame f = make(kCobSdoResponseBase + node, 8);
  switch (m.kind) {
    case SdoKind::kDownloadResponse:
      f.data[0] = 0x60;
      put_multiplexer(f, m);
      break;
    case SdoKind::kUploadResponse:
      ROBOTENIS_TRY(put_expedited(f, 0x43, m));
      break;
    case SdoKind::kAbort:
      put_abort(f, m);
      break;
    default:
      return Status::kInvalidArgument;
  }
  out = f;
  return Status::kOk;
}

Status decode_sdo_request(const can::Frame& f, std::uint8_t& node, SdoMessage& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobSdoRequestBase, 8, n)) {
    return Status::kMalformed;
  }
  SdoMessage m;
  const std::uint8_t cs = f.data[0];
  get_multiplexer(f, m);
  switch (cs >> 5) {
    case 1:  // initiate download
      if ((cs & 0x02U) == 0) {
        m.kind = SdoKind::kUnsupported;  // segmented download
        break;
      }
      m.kind = SdoKind::kDownloadRequest;
      m.size_indicated = (cs & 0x01U) != 0;
      m.size = m.size_indicated ? static_cast<std::uint8_t>(4U - ((cs >> 2) & 0x03U)) : 4;
      m.value = get_u32(f, 4);
      if (m.size < 4) {
        m.value &= (1U << (8U * m.size)) - 1U;
      }
      break;
    case 2:  // initiate upload
      m.kind = SdoKind::kUploadRequest;
      break;
    case 4:
      m.kind = SdoKind::kAbort;
      m.abort_code = get_u32(f, 4);
      break;
    case 0: case 3: case 5: case 6:  // segments and block transfers
      m.kind = SdoKind::kUnsupported;
      break;
    default:
      return Status::kMalformed;
  }
  node = n;
  out = m;
  return Status::kOk;
}

Status decode_sdo_response(const can::Frame& f, std::uint8_t& node, SdoMessage& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobSdoResponseBase, 8, n)) {
    return Status::kMalformed;
  }
  SdoMessage m;
  const std::uint8_t cs = f.data[0];
  get_multiplexer(f, m);
  switch (cs >> 5) {
    case 3:  // initiate download response
      m.kind = SdoKind::kDownloadResponse;
      break;
    case 2:  // initiate upload response
      if ((cs & 0x02U) == 0) {
        m.kind = SdoKind::kUnsupported;  // segmented upload
        break;
      }
      m.kind = SdoKind::kUploadResponse;
      m.size_indicated = (cs & 0x01U) != 0;
      m.size = m.size_indicated ? static_cast<std::uint8_t>(4U - ((cs >> 2) & 0x03U)) : 4;
      m.value = get_u32(f, 4);
      if (m.size < 4) {
        m.value &= (1U << (8U * m.size)) - 1U;
      }
      break;
    case 4:
      m.kind = SdoKind::kAbort;
      m.abort_code = get_u32(f, 4);
      break;
    case 0: case 1: case 5: case 6:  // segments and block transfers
      m.kind = SdoKind::kUnsupported;
      break;
    default:
      return Status::kMalformed;
  }
  node = n;
  out = m;
  return Status::kOk;
}

const char* to_string(PowerState s) {
  switch (s) {
    case PowerState::kNotReadyToSwitchOn: return "not ready to switch on";
    case PowerState::kSwitchOnDisabled: return "switch on disabled";
    case PowerState::kReadyToSwitchOn: return "ready to switch on";
    case PowerState::kSwitchedOn: return "switched on";
    case PowerState::kOperationEnabled: return "operation enabled";
    case PowerState::kQuickStopActive: return "quick stop active";
    case PowerState::kFaultReactionActive: return "fault reaction active";
    case PowerState::kFault: return "fault";
    case PowerState::kUnknown: return "unknown";
  }
  return "unknown";
}

PowerState decode_statusword(std::uint16_t sw) {
  // CiA 402-2 table 30: bits 0..3 and 6 (and 5 where it matters).
  const unsigned a = sw & 0x4FU;
  const unsigned b = sw & 0x6FU;
  if (a == 0x00U) return PowerState::kNotReadyToSwitchOn;
  if (a == 0x40U) return PowerState::kSwitchOnDisabled;
  if (b == 0x21U) return PowerState::kReadyToSwitchOn;
  if (b == 0x23U) return PowerState::kSwitchedOn;
  if (b == 0x27U) return PowerState::kOperationEnabled;
  if (b == 0x07U) return PowerState::kQuickStopActive;
  if (a == 0x0FU) return PowerState::kFaultReactionActive;
  if (a == 0x08U) return PowerState::kFault;
  return PowerState::kUnknown;
}

}  // namespace robotenis::canopen
