#include "drivers/canopen/codec.hpp"

namespace robotenis::canopen {
namespace {

constexpr std::uint32_t kByteMask = 0xFFU;
constexpr std::uint32_t kSignBit32 = 0x80000000U;

// Frame layouts (CiA 301): DLCs and byte offsets.
constexpr std::uint8_t kNmtDlc = 2;
constexpr std::size_t kNmtNodeByte = 1;  // byte 0: the command
constexpr std::uint8_t kHeartbeatDlc = 1;
constexpr std::uint8_t kEmcyDlc = 8;
constexpr std::size_t kEmcyRegisterByte = 2;  // bytes 0..1: the error code
constexpr std::size_t kEmcyVendorByte = 3;
constexpr std::size_t kPdoValueByte = 2;  // bytes 0..1: control/statusword
constexpr std::uint8_t kSdoDlc = 8;
constexpr std::size_t kSdoIndexByte = 1;  // byte 0: the command specifier
constexpr std::size_t kSdoSubindexByte = 3;
constexpr std::size_t kSdoDataByte = 4;

// SDO command specifiers, CiA 301 section 7.2.4.3: the top three bits say the
// service; for initiate download / upload, bits 3..2 = n (bytes not used),
// bit 1 = e (expedited), bit 0 = s (size indicated).
constexpr unsigned kCsShift = 5;
constexpr unsigned kCsUnusedShift = 2;
constexpr unsigned kCsUnusedMask = 0x03U;
constexpr unsigned kCsExpedited = 0x02U;
constexpr unsigned kCsSizeIndicated = 0x01U;
// Client (request) and server (response) services.
constexpr unsigned kCcsDownloadSegment = 0;
constexpr unsigned kCcsInitiateDownload = 1;
constexpr unsigned kCcsInitiateUpload = 2;
constexpr unsigned kCcsUploadSegment = 3;
constexpr unsigned kScsUploadSegment = 0;
constexpr unsigned kScsDownloadSegment = 1;
constexpr unsigned kScsInitiateUpload = 2;
constexpr unsigned kScsInitiateDownload = 3;
constexpr unsigned kCsAbort = 4;
constexpr unsigned kCsBlockDownload = 5;
constexpr unsigned kCsBlockUpload = 6;
// Whole command bytes.
constexpr std::uint8_t kCmdDownloadExpedited = 0x23;  // ccs 1, e, s
constexpr std::uint8_t kCmdUploadRequest = 0x40;      // ccs 2
constexpr std::uint8_t kCmdDownloadResponse = 0x60;   // scs 3
constexpr std::uint8_t kCmdUploadExpedited = 0x43;    // scs 2, e, s
constexpr std::uint8_t kCmdAbort = 0x80;              // cs 4

// The statusword bits that tell the power state (CiA 402-2 table 30): bits
// 0..3 and 6, and with bit 5 (quick stop) where it matters.
constexpr unsigned kSwStateMask = 0x4FU;
constexpr unsigned kSwStateMaskWithQuickStop = 0x6FU;
constexpr unsigned kSwStateNotReadyToSwitchOn = 0x00U;
constexpr unsigned kSwStateSwitchOnDisabled = 0x40U;
constexpr unsigned kSwStateReadyToSwitchOn = 0x21U;
constexpr unsigned kSwStateSwitchedOn = 0x23U;
constexpr unsigned kSwStateOperationEnabled = 0x27U;
constexpr unsigned kSwStateQuickStopActive = 0x07U;
constexpr unsigned kSwStateFaultReactionActive = 0x0FU;
constexpr unsigned kSwStateFault = 0x08U;

void put_u16(can::Frame& f, std::size_t at, std::uint16_t v) {
  f.data[at] = static_cast<std::uint8_t>(v & kByteMask);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> kBitsPerByte);
}

void put_u32(can::Frame& f, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < kSizeU32; ++i) {
    f.data[at + i] = static_cast<std::uint8_t>((v >> (kBitsPerByte * i)) & kByteMask);
  }
}

std::uint16_t get_u16(const can::Frame& f, std::size_t at) {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << kBitsPerByte));
}

std::uint32_t get_u32(const can::Frame& f, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < kSizeU32; ++i) {
    v |= std::uint32_t{f.data[at + i]} << (kBitsPerByte * i);
  }
  return v;
}

// Two's complement without implementation-defined conversions.
std::int32_t to_i32(std::uint32_t v) {
  return v < kSignBit32 ? static_cast<std::int32_t>(v) : -static_cast<std::int32_t>(~v) - 1;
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
  switch (static_cast<NmtState>(s)) {
    case NmtState::kBootUp:
    case NmtState::kStopped:
    case NmtState::kOperational:
    case NmtState::kPreOperational: return true;
  }
  return false;
}

bool valid_nmt_command(std::uint8_t c) {
  switch (static_cast<NmtCommand>(c)) {
    case NmtCommand::kStart:
    case NmtCommand::kStop:
    case NmtCommand::kEnterPreOperational:
    case NmtCommand::kResetNode:
    case NmtCommand::kResetCommunication: return true;
  }
  return false;
}

void put_multiplexer(can::Frame& f, const SdoMessage& m) {
  put_u16(f, kSdoIndexByte, m.index);
  f.data[kSdoSubindexByte] = m.subindex;
}

void get_multiplexer(const can::Frame& f, SdoMessage& m) {
  m.index = get_u16(f, kSdoIndexByte);
  m.subindex = f.data[kSdoSubindexByte];
}

// The data size an initiate command gives: 4 - n, or 4 when not indicated.
std::uint8_t expedited_size(std::uint8_t cs) {
  return (cs & kCsSizeIndicated) != 0 ? static_cast<std::uint8_t>(kSizeU32 - ((cs >> kCsUnusedShift) & kCsUnusedMask))
                                      : kSizeU32;
}

// The value and size of an expedited download request or upload response.
void get_expedited(const can::Frame& f, SdoMessage& m) {
  const std::uint8_t cs = f.data[0];
  m.size_indicated = (cs & kCsSizeIndicated) != 0;
  m.size = expedited_size(cs);
  m.value = get_u32(f, kSdoDataByte) & sdo_value_mask(m.size);
}

}  // namespace

CobId classify(std::uint32_t id) {
  if (id > kCobIdMask) {
    return {};
  }
  if (id == kCobNmt) {
    return {FrameKind::kNmt, 0};
  }
  if (id == kCobSync) {
    return {FrameKind::kSync, 0};
  }
  const std::uint32_t fn = id & kCobFunctionMask;
  const auto node = static_cast<std::uint8_t>(id & kCobNodeMask);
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
  can::Frame f = make(kCobNmt, kNmtDlc);
  f.data[0] = static_cast<std::uint8_t>(cmd);
  f.data[kNmtNodeByte] = node;
  return f;
}

Status decode_nmt(const can::Frame& f, NmtCommand& cmd, std::uint8_t& node) {
  if (f.extended || f.remote || f.id != kCobNmt || f.dlc != kNmtDlc || f.data[kNmtNodeByte] > kMaxNodeId ||
      !valid_nmt_command(f.data[0])) {
    return Status::kMalformed;
  }
  cmd = static_cast<NmtCommand>(f.data[0]);
  node = f.data[kNmtNodeByte];
  return Status::kOk;
}

can::Frame encode_sync() { return make(kCobSync, 0); }

Status decode_sync(const can::Frame& f) {
  return (!f.extended && !f.remote && f.id == kCobSync && f.dlc == 0) ? Status::kOk : Status::kMalformed;
}

can::Frame encode_heartbeat(std::uint8_t node, NmtState state) {
  can::Frame f = make(kCobHeartbeatBase + node, kHeartbeatDlc);
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

Status decode_heartbeat(const can::Frame& f, std::uint8_t& node, NmtState& state) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobHeartbeatBase, kHeartbeatDlc, n) || !valid_nmt_state(f.data[0])) {
    return Status::kMalformed;
  }
  node = n;
  state = static_cast<NmtState>(f.data[0]);
  return Status::kOk;
}

can::Frame encode_emcy(std::uint8_t node, const Emcy& e) {
  can::Frame f = make(kCobEmcyBase + node, kEmcyDlc);
  put_u16(f, 0, e.error_code);
  f.data[kEmcyRegisterByte] = e.error_register;
  for (std::size_t i = 0; i < e.vendor.size(); ++i) {
    f.data[kEmcyVendorByte + i] = e.vendor[i];
  }
  return f;
}

Status decode_emcy(const can::Frame& f, std::uint8_t& node, Emcy& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobEmcyBase, kEmcyDlc, n)) {
    return Status::kMalformed;
  }
  node = n;
  out.error_code = get_u16(f, 0);
  out.error_register = f.data[kEmcyRegisterByte];
  for (std::size_t i = 0; i < out.vendor.size(); ++i) {
    out.vendor[i] = f.data[kEmcyVendorByte + i];
  }
  return Status::kOk;
}

can::Frame encode_rpdo1(std::uint8_t node, const Rpdo1& p) {
  can::Frame f = make(kCobRpdo1Base + node, kRpdo1Dlc);
  put_u16(f, 0, p.controlword);
  put_u32(f, kPdoValueByte, static_cast<std::uint32_t>(p.target_velocity_counts_s));
  return f;
}

Status decode_rpdo1(const can::Frame& f, std::uint8_t& node, Rpdo1& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobRpdo1Base, kRpdo1Dlc, n)) {
    return Status::kMalformed;
  }
  node = n;
  out.controlword = get_u16(f, 0);
  out.target_velocity_counts_s = to_i32(get_u32(f, kPdoValueByte));
  return Status::kOk;
}

can::Frame encode_tpdo1(std::uint8_t node, const Tpdo1& p) {
  can::Frame f = make(kCobTpdo1Base + node, kTpdo1Dlc);
  put_u16(f, 0, p.statusword);
  put_u32(f, kPdoValueByte, static_cast<std::uint32_t>(p.position_counts));
  return f;
}

Status decode_tpdo1(const can::Frame& f, std::uint8_t& node, Tpdo1& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobTpdo1Base, kTpdo1Dlc, n)) {
    return Status::kMalformed;
  }
  node = n;
  out.statusword = get_u16(f, 0);
  out.position_counts = to_i32(get_u32(f, kPdoValueByte));
  return Status::kOk;
}

namespace {

// An expedited transfer's data: the command byte `base` with n (4 - size,
// the bytes that hold no data) in bits 3..2, then the multiplexer and the value.
Status put_expedited(can::Frame& f, std::uint8_t base, const SdoMessage& m) {
  if (m.size < kSizeU8 || m.size > kSizeU32) {
    return Status::kInvalidArgument;
  }
  f.data[0] = static_cast<std::uint8_t>(base | ((kSizeU32 - m.size) << kCsUnusedShift));
  put_multiplexer(f, m);
  put_u32(f, kSdoDataByte, m.value & sdo_value_mask(m.size));
  return Status::kOk;
}

void put_abort(can::Frame& f, const SdoMessage& m) {
  f.data[0] = kCmdAbort;
  put_multiplexer(f, m);
  put_u32(f, kSdoDataByte, m.abort_code);
}

}  // namespace

Status encode_sdo_request(std::uint8_t node, const SdoMessage& m, can::Frame& out) {
  if (!valid_node(node)) {
    return Status::kInvalidArgument;
  }
  can::Frame f = make(kCobSdoRequestBase + node, kSdoDlc);
  switch (m.kind) {
    case SdoKind::kDownloadRequest: ROBOTENIS_TRY(put_expedited(f, kCmdDownloadExpedited, m)); break;
    case SdoKind::kUploadRequest:
      f.data[0] = kCmdUploadRequest;
      put_multiplexer(f, m);
      break;
    case SdoKind::kAbort: put_abort(f, m); break;
    default: return Status::kInvalidArgument;
  }
  out = f;
  return Status::kOk;
}

Status encode_sdo_response(std::uint8_t node, const SdoMessage& m, can::Frame& out) {
  if (!valid_node(node)) {
    return Status::kInvalidArgument;
  }
  can::Frame f = make(kCobSdoResponseBase + node, kSdoDlc);
  switch (m.kind) {
    case SdoKind::kDownloadResponse:
      f.data[0] = kCmdDownloadResponse;
      put_multiplexer(f, m);
      break;
    case SdoKind::kUploadResponse: ROBOTENIS_TRY(put_expedited(f, kCmdUploadExpedited, m)); break;
    case SdoKind::kAbort: put_abort(f, m); break;
    default: return Status::kInvalidArgument;
  }
  out = f;
  return Status::kOk;
}

Status decode_sdo_request(const can::Frame& f, std::uint8_t& node, SdoMessage& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobSdoRequestBase, kSdoDlc, n)) {
    return Status::kMalformed;
  }
  SdoMessage m;
  const std::uint8_t cs = f.data[0];
  get_multiplexer(f, m);
  switch (cs >> kCsShift) {
    case kCcsInitiateDownload:
      if ((cs & kCsExpedited) == 0) {
        m.kind = SdoKind::kUnsupported;  // segmented download
        break;
      }
      m.kind = SdoKind::kDownloadRequest;
      get_expedited(f, m);
      break;
    case kCcsInitiateUpload: m.kind = SdoKind::kUploadRequest; break;
    case kCsAbort:
      m.kind = SdoKind::kAbort;
      m.abort_code = get_u32(f, kSdoDataByte);
      break;
    case kCcsDownloadSegment:
    case kCcsUploadSegment:
    case kCsBlockDownload:
    case kCsBlockUpload: m.kind = SdoKind::kUnsupported; break;
    default: return Status::kMalformed;
  }
  node = n;
  out = m;
  return Status::kOk;
}

Status decode_sdo_response(const can::Frame& f, std::uint8_t& node, SdoMessage& out) {
  std::uint8_t n = 0;
  if (!node_frame(f, kCobSdoResponseBase, kSdoDlc, n)) {
    return Status::kMalformed;
  }
  SdoMessage m;
  const std::uint8_t cs = f.data[0];
  get_multiplexer(f, m);
  switch (cs >> kCsShift) {
    case kScsInitiateDownload: m.kind = SdoKind::kDownloadResponse; break;
    case kScsInitiateUpload:
      if ((cs & kCsExpedited) == 0) {
        m.kind = SdoKind::kUnsupported;  // segmented upload
        break;
      }
      m.kind = SdoKind::kUploadResponse;
      get_expedited(f, m);
      break;
    case kCsAbort:
      m.kind = SdoKind::kAbort;
      m.abort_code = get_u32(f, kSdoDataByte);
      break;
    case kScsUploadSegment:
    case kScsDownloadSegment:
    case kCsBlockDownload:
    case kCsBlockUpload: m.kind = SdoKind::kUnsupported; break;
    default: return Status::kMalformed;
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
  const unsigned a = sw & kSwStateMask;
  const unsigned b = sw & kSwStateMaskWithQuickStop;
  if (a == kSwStateNotReadyToSwitchOn) return PowerState::kNotReadyToSwitchOn;
  if (a == kSwStateSwitchOnDisabled) return PowerState::kSwitchOnDisabled;
  if (b == kSwStateReadyToSwitchOn) return PowerState::kReadyToSwitchOn;
  if (b == kSwStateSwitchedOn) return PowerState::kSwitchedOn;
  if (b == kSwStateOperationEnabled) return PowerState::kOperationEnabled;
  if (b == kSwStateQuickStopActive) return PowerState::kQuickStopActive;
  if (a == kSwStateFaultReactionActive) return PowerState::kFaultReactionActive;
  if (a == kSwStateFault) return PowerState::kFault;
  return PowerState::kUnknown;
}

}  // namespace robotenis::canopen
