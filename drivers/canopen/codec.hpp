// CANopen (CiA 301) and CiA 402 frames as the drive bus uses them (SPEC
// section 8): NMT, SYNC, heartbeat, EMCY, expedited SDO, and the one RPDO /
// TPDO pair each drive exchanges every cycle. Pure functions on can::Frame;
// no state, no allocation, no OS.
//
// Every decoder checks the frame's form (standard id, data frame, exact DLC,
// known command) and returns kMalformed otherwise, so that the caller can
// count the frame and ignore it. Multi-byte values are little endian.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/status.hpp"
#include "drivers/can/can_frame.hpp"
#include "params/robot_params.hpp"

namespace robotenis::canopen {

// ---- COB-IDs of the predefined connection set (CiA 301 section 7.3.5) ----
inline constexpr std::uint32_t kCobNmt = 0x000;
inline constexpr std::uint32_t kCobSync = 0x080;
inline constexpr std::uint32_t kCobEmcyBase = 0x080;         // + node id
inline constexpr std::uint32_t kCobTpdo1Base = 0x180;        // + node id, drive -> master
inline constexpr std::uint32_t kCobRpdo1Base = 0x200;        // + node id, master -> drive
inline constexpr std::uint32_t kCobSdoResponseBase = 0x580;  // + node id, server -> client
inline constexpr std::uint32_t kCobSdoRequestBase = 0x600;   // + node id, client -> server
inline constexpr std::uint32_t kCobHeartbeatBase = 0x700;    // + node id

/// CiA 301 node ids are 1..127; the range has one owner, the robot parameters.
inline constexpr std::uint8_t kMaxNodeId = kMaxCanNodeId;
/// The function code is the top 4 of the 11 bits, the node id the low 7.
inline constexpr std::uint32_t kCobFunctionMask = 0x780;
inline constexpr std::uint32_t kCobNodeMask = 0x07F;
/// Every bit of a standard identifier: a filter on one exact COB-ID.
inline constexpr std::uint32_t kCobIdMask = 0x7FF;
inline constexpr std::uint8_t kRpdo1Dlc = 6;
inline constexpr std::uint8_t kTpdo1Dlc = 6;

// ---- Receive filters (for any can::CanBus backend that filters) ----
/// The frames the master takes from each drive: TPDO1, EMCY, SDO response, heartbeat.
inline constexpr std::size_t kMasterFiltersPerNode = 4;
/// The frames a drive takes: NMT, SYNC, its RPDO1, its SDO requests.
inline constexpr std::size_t kDriveFilterCount = 4;

/// One filter that passes exactly the standard frame with this COB-ID.
constexpr can::Filter exact_cob_filter(std::uint32_t cob_id) { return can::Filter{cob_id, kCobIdMask, false}; }

/// The master's receive filters for the drives `node_ids` (1..127, as
/// validate(RobotParams) checks them): per node, in this order, its TPDO1, EMCY,
/// SDO response and heartbeat. Nothing else reaches the master.
template <std::size_t N>
constexpr std::array<can::Filter, kMasterFiltersPerNode * N> master_receive_filters(
    const std::array<std::uint8_t, N>& node_ids) {
  std::array<can::Filter, kMasterFiltersPerNode * N> f{};
  std::size_t k = 0;
  for (const std::uint8_t node : node_ids) {
    const std::uint32_t id = node;
    f[k++] = exact_cob_filter(kCobTpdo1Base + id);
    f[k++] = exact_cob_filter(kCobEmcyBase + id);
    f[k++] = exact_cob_filter(kCobSdoResponseBase + id);
    f[k++] = exact_cob_filter(kCobHeartbeatBase + id);
  }
  return f;
}

/// A drive node's receive filters: NMT (to all nodes or to it), SYNC, its RPDO1
/// and its SDO requests, in this order.
constexpr std::array<can::Filter, kDriveFilterCount> drive_receive_filters(std::uint8_t node_id) {
  return {exact_cob_filter(kCobNmt), exact_cob_filter(kCobSync), exact_cob_filter(kCobRpdo1Base + node_id),
          exact_cob_filter(kCobSdoRequestBase + node_id)};
}

/// What a received identifier is, from the master's point of view.
enum class FrameKind : std::uint8_t {
  kNmt,
  kSync,
  kEmcy,
  kTpdo1,
  kRpdo1,
  kSdoResponse,
  kSdoRequest,
  kHeartbeat,
  kOther,  // not part of the predefined set this bus uses
};

struct CobId {
  FrameKind kind = FrameKind::kOther;
  std::uint8_t node = 0;  // 1..127; 0 for NMT, SYNC and kOther
};

/// Splits an 11-bit identifier into its function and node id.
CobId classify(std::uint32_t id);

// ---- NMT ----
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

/// NMT states as the heartbeat carries them.
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

const char* to_string(NmtState s);

/// NMT command to `node` (0: every node). 2 bytes: command, node.
can::Frame encode_nmt(NmtCommand cmd, std::uint8_t node);
/// @retval kMalformed  not id 0x000, DLC != 2, unknown command or node > 127
Status decode_nmt(const can::Frame& f, NmtCommand& cmd, std::uint8_t& node);

// ---- SYNC ----
can::Frame encode_sync();
/// @retval kMalformed  not id 0x080 or DLC != 0 (this bus runs no SYNC counter)
Status decode_sync(const can::Frame& f);

// ---- Heartbeat ----
can::Frame encode_heartbeat(std::uint8_t node, NmtState state);
/// @retval kMalformed  not 0x701..0x77F, DLC != 1 or an unknown state
Status decode_heartbeat(const can::Frame& f, std::uint8_t& node, NmtState& state);

// ---- EMCY ----
/// Manufacturer-specific bytes of an EMCY, after the code and the error register.
inline constexpr std::size_t kEmcyVendorBytes = 5;
struct Emcy {
  std::uint16_t error_code = 0;     // CiA 301 / 402 error code; 0x0000 = error reset
  std::uint8_t error_register = 0;  // object 0x1001
  std::array<std::uint8_t, kEmcyVendorBytes> vendor{};
};

can::Frame encode_emcy(std::uint8_t node, const Emcy& e);
/// @retval kMalformed  not 0x081..0x0FF or DLC != 8
Status decode_emcy(const can::Frame& f, std::uint8_t& node, Emcy& out);

// ---- PDO1 pair, CSV mapping ----
/// RPDO1: controlword 0x6040 (u16), target velocity 0x60FF (i32, counts/s).
struct Rpdo1 {
  std::uint16_t controlword = 0;
  std::int32_t target_velocity_counts_s = 0;
};
/// TPDO1: statusword 0x6041 (u16), position actual 0x6064 (i32, counts).
struct Tpdo1 {
  std::uint16_t statusword = 0;
  std::int32_t position_counts = 0;
};

can::Frame encode_rpdo1(std::uint8_t node, const Rpdo1& p);
/// @retval kMalformed  not 0x201..0x27F, remote or DLC != 6
Status decode_rpdo1(const can::Frame& f, std::uint8_t& node, Rpdo1& out);
can::Frame encode_tpdo1(std::uint8_t node, const Tpdo1& p);
/// @retval kMalformed  not 0x181..0x1FF, remote or DLC != 6
Status decode_tpdo1(const can::Frame& f, std::uint8_t& node, Tpdo1& out);

// ---- SDO, expedited transfers only ----
enum class SdoKind : std::uint8_t {
  kDownloadRequest,   // client -> server: write `value` (size bytes)
  kDownloadResponse,  // server -> client: written
  kUploadRequest,     // client -> server: read
  kUploadResponse,    // server -> client: `value` (size bytes; 4 when not indicated)
  kAbort,             // either way: `abort_code`
  kUnsupported,       // a well-formed segmented or block transfer command
};

/// Data bytes an expedited transfer carries at most.
inline constexpr std::uint8_t kSdoExpeditedMaxBytes = 4;

struct SdoMessage {
  SdoKind kind = SdoKind::kAbort;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;                    // little endian bytes 4..7, only the first `size` used
  std::uint8_t size = kSdoExpeditedMaxBytes;  // 1..4 data bytes
  bool size_indicated = true;                 // upload response: the s bit
  std::uint32_t abort_code = 0;
};

// SDO abort codes (CiA 301 table 22) that this bus uses.
inline constexpr std::uint32_t kAbortTimeout = 0x05040000;
inline constexpr std::uint32_t kAbortCommandUnknown = 0x05040001;
inline constexpr std::uint32_t kAbortUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kAbortReadOnly = 0x06010002;
inline constexpr std::uint32_t kAbortNoObject = 0x06020000;
inline constexpr std::uint32_t kAbortNotMappable = 0x06040041;
inline constexpr std::uint32_t kAbortPdoTooLong = 0x06040042;
inline constexpr std::uint32_t kAbortLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kAbortNoSubindex = 0x06090011;
inline constexpr std::uint32_t kAbortValueRange = 0x06090030;
inline constexpr std::uint32_t kAbortDeviceState = 0x08000022;

/// A request from the master (client) to `node`'s server: COB-ID 0x600 + node.
/// Kinds: kDownloadRequest (size 1..4), kUploadRequest, kAbort.
/// @retval kInvalidArgument  another kind, size outside 1..4, or node outside 1..127
Status encode_sdo_request(std::uint8_t node, const SdoMessage& m, can::Frame& out);
/// A response from `node`'s server: COB-ID 0x580 + node.
/// Kinds: kDownloadResponse, kUploadResponse (size 1..4), kAbort.
/// @retval kInvalidArgument  another kind, size outside 1..4, or node outside 1..127
Status encode_sdo_response(std::uint8_t node, const SdoMessage& m, can::Frame& out);
/// Decodes a request (0x601..0x67F) as a server sees it.
/// @retval kMalformed  wrong id range or DLC != 8, or an unknown command specifier
Status decode_sdo_request(const can::Frame& f, std::uint8_t& node, SdoMessage& out);
/// Decodes a response (0x581..0x5FF) as the client sees it.
/// @retval kMalformed  wrong id range or DLC != 8, or an unknown command specifier
Status decode_sdo_response(const can::Frame& f, std::uint8_t& node, SdoMessage& out);

// ---- CiA 402 power state machine (CiA 402-2 section 6.2) ----
enum class PowerState : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,  // a bit pattern the table does not define
};

const char* to_string(PowerState s);

/// The state a statusword (0x6041) reports.
PowerState decode_statusword(std::uint16_t statusword);

// Statusword bits.
inline constexpr std::uint16_t kSwReadyToSwitchOn = 1U << 0;
inline constexpr std::uint16_t kSwSwitchedOn = 1U << 1;
inline constexpr std::uint16_t kSwOperationEnabled = 1U << 2;
inline constexpr std::uint16_t kSwFault = 1U << 3;
inline constexpr std::uint16_t kSwVoltageEnabled = 1U << 4;
inline constexpr std::uint16_t kSwQuickStop = 1U << 5;  // 0 = quick stop active
inline constexpr std::uint16_t kSwSwitchOnDisabled = 1U << 6;
inline constexpr std::uint16_t kSwWarning = 1U << 7;
inline constexpr std::uint16_t kSwRemote = 1U << 9;

// Controlword commands (CiA 402-2 table 3), with the bits that are "don't care" at 0.
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCwQuickStop = 0x0002;
inline constexpr std::uint16_t kCwShutdown = 0x0006;
inline constexpr std::uint16_t kCwSwitchOn = 0x0007;
inline constexpr std::uint16_t kCwDisableOperation = 0x0007;
inline constexpr std::uint16_t kCwEnableOperation = 0x000F;
inline constexpr std::uint16_t kCwFaultReset = 0x0080;  // acts on the rising edge of bit 7

// ---- Object dictionary entries the master configures ----
inline constexpr std::uint16_t kObjDeviceType = 0x1000;
inline constexpr std::uint16_t kObjProducerHeartbeatTime = 0x1017;  // u16, ms
inline constexpr std::uint16_t kObjRpdo1Communication = 0x1400;     // sub 1 COB-ID u32, sub 2 type u8
inline constexpr std::uint16_t kObjRpdo1Mapping = 0x1600;           // sub 0 count u8, sub 1.. u32
inline constexpr std::uint16_t kObjTpdo1Communication = 0x1800;
inline constexpr std::uint16_t kObjTpdo1Mapping = 0x1A00;
inline constexpr std::uint16_t kObjControlword = 0x6040;
inline constexpr std::uint16_t kObjStatusword = 0x6041;
inline constexpr std::uint16_t kObjModesOfOperation = 0x6060;         // i8
inline constexpr std::uint16_t kObjModesOfOperationDisplay = 0x6061;  // i8
inline constexpr std::uint16_t kObjPositionActual = 0x6064;           // i32, counts
inline constexpr std::uint16_t kObjInterpolationPeriod = 0x60C2;      // sub 1 u8 units, sub 2 i8 index (10^x s)
inline constexpr std::uint16_t kObjTargetVelocity = 0x60FF;           // i32, counts/s

// Sub-indices of the PDO communication and mapping records.
inline constexpr std::uint8_t kSubPdoCobId = 1;             // communication: COB-ID, u32
inline constexpr std::uint8_t kSubPdoTransmissionType = 2;  // communication: type, u8
inline constexpr std::uint8_t kSubPdoMappingCount = 0;      // mapping: number of entries, u8
// Sub-indices of 0x60C2.
inline constexpr std::uint8_t kSubInterpolationUnits = 1;
inline constexpr std::uint8_t kSubInterpolationIndex = 2;

// Sizes of the object types in SDO transfers [bytes] and in PDO mappings [bits].
inline constexpr std::uint8_t kSizeU8 = 1;
inline constexpr std::uint8_t kSizeU16 = 2;
inline constexpr std::uint8_t kSizeU32 = 4;
inline constexpr std::uint8_t kBitsPerByte = 8;
inline constexpr std::uint8_t kBitsU16 = 16;
inline constexpr std::uint8_t kBitsU32 = 32;

/// The bits of a `size`-byte SDO value (1..4) within its 32-bit field.
constexpr std::uint32_t sdo_value_mask(std::uint8_t size) {
  return size >= kSizeU32 ? UINT32_MAX : ((1U << (kBitsPerByte * size)) - 1U);
}

inline constexpr std::int8_t kModeCyclicSyncVelocity = 9;
inline constexpr std::uint32_t kPdoCobIdInvalid = 0x80000000U;  // bit 31: PDO does not exist
inline constexpr std::uint8_t kPdoTypeSyncEvery1 = 1;           // synchronous, every SYNC

/// A PDO mapping entry: index << 16 | subindex << 8 | length in bits.
constexpr std::uint32_t pdo_mapping(std::uint16_t index, std::uint8_t subindex, std::uint8_t bits) {
  return (std::uint32_t{index} << kBitsU16) | (std::uint32_t{subindex} << kBitsPerByte) | bits;
}

}  // namespace robotenis::canopen
