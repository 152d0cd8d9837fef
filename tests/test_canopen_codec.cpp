// CANopen codec, units, bus load and the SDO client: exact bytes against CiA
// 301 / 402 frames written out by hand, round trips, every decoder refusing a
// wrong DLC, the 32-bit position wrap-around against a 64-bit reference walk,
// and the SDO client against a scripted server on the in-memory bus.
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>

#include "drivers/can/can_frame.hpp"
#include "drivers/can/memory_bus.hpp"
#include "drivers/canopen/bus_load.hpp"
#include "drivers/canopen/codec.hpp"
#include "drivers/canopen/sdo_client.hpp"
#include "drivers/canopen/units.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using namespace robotenis::canopen;
using robotenis::can::Frame;

namespace {

#define STATUS_EQUAL(expected, actual) LONGS_EQUAL(static_cast<int>(expected), static_cast<int>(actual))

void check_bytes(const Frame& f, std::uint32_t id, std::initializer_list<int> bytes) {
  LONGS_EQUAL(id, f.id);
  CHECK_FALSE(f.extended);
  CHECK_FALSE(f.remote);
  LONGS_EQUAL(bytes.size(), f.dlc);
  std::size_t i = 0;
  for (const int b : bytes) {
    LONGS_EQUAL(b, f.data[i]);
    ++i;
  }
}

Frame raw(std::uint32_t id, std::initializer_list<int> bytes) {
  Frame f;
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (const int b : bytes) {
    f.data[i++] = static_cast<std::uint8_t>(b);
  }
  return f;
}

Frame with_dlc(Frame f, std::uint8_t dlc) {
  f.dlc = dlc;
  return f;
}

}  // namespace

TEST_GROUP(CanopenCodec){};

TEST(CanopenCodec, Rpdo1ExactBytesAndRoundTrip) {
  // Controlword 0x000F, target velocity -1000 counts/s = 0xFFFFFC18, little endian.
  const Frame f = encode_rpdo1(2, Rpdo1{0x000F, -1000});
  check_bytes(f, 0x202, {0x0F, 0x00, 0x18, 0xFC, 0xFF, 0xFF});
  std::uint8_t node = 0;
  Rpdo1 back;
  STATUS_EQUAL(Status::kOk, decode_rpdo1(f, node, back));
  LONGS_EQUAL(2, node);
  LONGS_EQUAL(0x000F, back.controlword);
  LONGS_EQUAL(-1000, back.target_velocity_counts_s);
  for (const std::int32_t v : {INT32_MIN, -1, 0, 1, 208608, INT32_MAX}) {
    STATUS_EQUAL(Status::kOk, decode_rpdo1(encode_rpdo1(127, Rpdo1{0x1234, v}), node, back));
    LONGS_EQUAL(v, back.target_velocity_counts_s);
    LONGS_EQUAL(0x1234, back.controlword);
    LONGS_EQUAL(127, node);
  }
}

TEST(CanopenCodec, Tpdo1ExactBytesAndRoundTrip) {
  const Frame f = encode_tpdo1(3, Tpdo1{0x0237, 0x12345678});
  check_bytes(f, 0x183, {0x37, 0x02, 0x78, 0x56, 0x34, 0x12});
  std::uint8_t node = 0;
  Tpdo1 back;
  STATUS_EQUAL(Status::kOk, decode_tpdo1(raw(0x181, {0x40, 0x02, 0xFE, 0xFF, 0xFF, 0x7F}), node, back));
  LONGS_EQUAL(1, node);
  LONGS_EQUAL(0x0240, back.statusword);
  LONGS_EQUAL(0x7FFFFFFE, back.position_counts);
  STATUS_EQUAL(Status::kOk, decode_tpdo1(raw(0x181, {0, 0, 0x00, 0x00, 0x00, 0x80}), node, back));
  LONGS_EQUAL(INT32_MIN, back.position_counts);
}

TEST(CanopenCodec, NmtSyncHeartbeatEmcyExactBytes) {
  check_bytes(encode_nmt(NmtCommand::kStart, 1), 0x000, {0x01, 0x01});
  check_bytes(encode_nmt(NmtCommand::kStop, 0), 0x000, {0x02, 0x00});
  check_bytes(encode_nmt(NmtCommand::kResetCommunication, 0), 0x000, {0x82, 0x00});
  check_bytes(encode_sync(), 0x080, {});
  check_bytes(encode_heartbeat(1, NmtState::kOperational), 0x701, {0x05});
  check_bytes(encode_heartbeat(3, NmtState::kPreOperational), 0x703, {0x7F});
  Emcy e;
  e.error_code = 0x2310;  // continuous overcurrent
  e.error_register = 0x03;
  e.vendor = {0xA1, 0, 0, 0, 0x5B};
  check_bytes(encode_emcy(2, e), 0x082, {0x10, 0x23, 0x03, 0xA1, 0, 0, 0, 0x5B});

  NmtCommand cmd = NmtCommand::kStop;
  std::uint8_t node = 9;
  STATUS_EQUAL(Status::kOk, decode_nmt(raw(0x000, {0x81, 0x02}), cmd, node));
  CHECK(cmd == NmtCommand::kResetNode);
  LONGS_EQUAL(2, node);
  STATUS_EQUAL(Status::kOk, decode_sync(encode_sync()));
  NmtState st = NmtState::kStopped;
  STATUS_EQUAL(Status::kOk, decode_heartbeat(raw(0x77F, {0x00}), node, st));
  LONGS_EQUAL(127, node);
  CHECK(st == NmtState::kBootUp);
  Emcy back;
  STATUS_EQUAL(Status::kOk, decode_emcy(encode_emcy(5, e), node, back));
  LONGS_EQUAL(5, node);
  LONGS_EQUAL(0x2310, back.error_code);
  LONGS_EQUAL(0x03, back.error_register);
  LONGS_EQUAL(0x5B, back.vendor[4]);
}

TEST(CanopenCodec, SdoRequestsExactBytes) {
  Frame f;
  SdoMessage m;
  m.kind = SdoKind::kDownloadRequest;
  m.index = 0x1400;
  m.subindex = 1;
  m.value = 0x80000201;
  m.size = 4;
  STATUS_EQUAL(Status::kOk, encode_sdo_request(1, m, f));
  check_bytes(f, 0x601, {0x23, 0x00, 0x14, 0x01, 0x01, 0x02, 0x00, 0x80});
  m.index = 0x6060;
  m.subindex = 0;
  m.value = 9;
  m.size = 1;
  STATUS_EQUAL(Status::kOk, encode_sdo_request(2, m, f));
  check_bytes(f, 0x602, {0x2F, 0x60, 0x60, 0x00, 0x09, 0x00, 0x00, 0x00});
  m.index = 0x1017;
  m.value = 10;
  m.size = 2;
  STATUS_EQUAL(Status::kOk, encode_sdo_request(3, m, f));
  check_bytes(f, 0x603, {0x2B, 0x17, 0x10, 0x00, 0x0A, 0x00, 0x00, 0x00});
  m.index = 0x60C2;
  m.subindex = 2;
  m.value = 0xFFFFFFFD;  // -3 as an int8: only the low byte goes out
  m.size = 1;
  STATUS_EQUAL(Status::kOk, encode_sdo_request(3, m, f));
  check_bytes(f, 0x603, {0x2F, 0xC2, 0x60, 0x02, 0xFD, 0x00, 0x00, 0x00});
  m.size = 3;
  m.value = 0x00ABCDEF;
  STATUS_EQUAL(Status::kOk, encode_sdo_request(3, m, f));
  LONGS_EQUAL(0x27, f.data[0]);

  SdoMessage up;
  up.kind = SdoKind::kUploadRequest;
  up.index = 0x6061;
  STATUS_EQUAL(Status::kOk, encode_sdo_request(1, up, f));
  check_bytes(f, 0x601, {0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0});

  SdoMessage ab;
  ab.kind = SdoKind::kAbort;
  ab.index = 0x6060;
  ab.abort_code = kAbortTimeout;
  STATUS_EQUAL(Status::kOk, encode_sdo_request(1, ab, f));
  check_bytes(f, 0x601, {0x80, 0x60, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05});

  m.size = 0;
  STATUS_EQUAL(Status::kInvalidArgument, encode_sdo_request(1, m, f));
  m.size = 5;
  STATUS_EQUAL(Status::kInvalidArgument, encode_sdo_request(1, m, f));
  m.size = 1;
  STATUS_EQUAL(Status::kInvalidArgument, encode_sdo_request(0, m, f));
  STATUS_EQUAL(Status::kInvalidArgument, encode_sdo_request(128, m, f));
  m.kind = SdoKind::kUploadResponse;
  STATUS_EQUAL(Status::kInvalidArgument, encode_sdo_request(1, m, f));
}

TEST(CanopenCodec, SdoResponsesDecoded) {
  std::uint8_t node = 0;
  SdoMessage m;
  STATUS_EQUAL(Status::kOk, decode_sdo_response(raw(0x581, {0x60, 0x00, 0x14, 0x01, 0, 0, 0, 0}), node, m));
  CHECK(m.kind == SdoKind::kDownloadResponse);
  LONGS_EQUAL(0x1400, m.index);
  LONGS_EQUAL(1, m.subindex);
  LONGS_EQUAL(1, node);

  // Expedited upload, 1 byte indicated: 0x4F; the unused bytes are garbage and ignored.
  STATUS_EQUAL(Status::kOk, decode_sdo_response(raw(0x582, {0x4F, 0x61, 0x60, 0x00, 0x09, 0xAA, 0xBB, 0xCC}), node, m));
  CHECK(m.kind == SdoKind::kUploadResponse);
  LONGS_EQUAL(1, m.size);
  LONGS_EQUAL(9, m.value);
  // 2 bytes: 0x4B.
  STATUS_EQUAL(Status::kOk, decode_sdo_response(raw(0x582, {0x4B, 0x17, 0x10, 0x00, 0x0A, 0x00, 0xBB, 0xCC}), node, m));
  LONGS_EQUAL(2, m.size);
  LONGS_EQUAL(10, m.value);
  // Expedited without size (0x42): four bytes.
  STATUS_EQUAL(Status::kOk, decode_sdo_response(raw(0x582, {0x42, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}), node, m));
  CHECK_FALSE(m.size_indicated);
  LONGS_EQUAL(4, m.size);
  LONGS_EQUAL(0x00020192, m.value);
  // Abort 0x06020000 (object does not exist), little endian.
  STATUS_EQUAL(Status::kOk, decode_sdo_response(raw(0x583, {0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06}), node, m));
  CHECK(m.kind == SdoKind::kAbort);
  LONGS_EQUAL(0x2000, m.index);
  LONGS_EQUAL(kAbortNoObject, m.abort_code);
  LONGS_EQUAL(3, node);
  // Segmented upload initiate (0x41, size 100): well formed but not served.
  STATUS_EQUAL(Status::kOk, decode_sdo_response(raw(0x581, {0x41, 0x08, 0x10, 0x00, 100, 0, 0, 0}), node, m));
  CHECK(m.kind == SdoKind::kUnsupported);
  // Command specifier 7 does not exist.
  STATUS_EQUAL(Status::kMalformed, decode_sdo_response(raw(0x581, {0xE0, 0, 0, 0, 0, 0, 0, 0}), node, m));

  // The server's view of the same requests.
  STATUS_EQUAL(Status::kOk, decode_sdo_request(raw(0x601, {0x2B, 0x17, 0x10, 0x00, 0x0A, 0x00, 0xEE, 0xEE}), node, m));
  CHECK(m.kind == SdoKind::kDownloadRequest);
  LONGS_EQUAL(2, m.size);
  LONGS_EQUAL(10, m.value);
  STATUS_EQUAL(Status::kOk, decode_sdo_request(raw(0x601, {0x40, 0x64, 0x60, 0x00, 0, 0, 0, 0}), node, m));
  CHECK(m.kind == SdoKind::kUploadRequest);
  LONGS_EQUAL(0x6064, m.index);
  STATUS_EQUAL(Status::kOk, decode_sdo_request(raw(0x601, {0x21, 0x08, 0x10, 0x00, 20, 0, 0, 0}), node, m));
  CHECK(m.kind == SdoKind::kUnsupported);  // segmented download

  // A response encoded by the codec decodes back.
  SdoMessage r;
  r.kind = SdoKind::kUploadResponse;
  r.index = 0x6064;
  r.value = 0xDEADBEEF;
  r.size = 4;
  Frame f;
  STATUS_EQUAL(Status::kOk, encode_sdo_response(4, r, f));
  check_bytes(f, 0x584, {0x43, 0x64, 0x60, 0x00, 0xEF, 0xBE, 0xAD, 0xDE});
  STATUS_EQUAL(Status::kOk, decode_sdo_response(f, node, m));
  LONGS_EQUAL(0xDEADBEEF, m.value);
}

TEST(CanopenCodec, EveryDecoderRejectsAWrongDlcOrForm) {
  std::uint8_t node = 0;
  Rpdo1 rp;
  Tpdo1 tp;
  Emcy e;
  NmtState st = NmtState::kBootUp;
  NmtCommand cmd = NmtCommand::kStart;
  SdoMessage m;
  const Frame tpdo = encode_tpdo1(1, Tpdo1{0x37, 5});
  for (const int d : {0, 2, 4, 5, 7, 8}) {
    const auto dlc = static_cast<std::uint8_t>(d);
    STATUS_EQUAL(Status::kMalformed, decode_tpdo1(with_dlc(tpdo, dlc), node, tp));
    STATUS_EQUAL(Status::kMalformed, decode_rpdo1(with_dlc(encode_rpdo1(1, Rpdo1{}), dlc), node, rp));
  }
  for (const int d : {0, 1, 7}) {
    const auto dlc = static_cast<std::uint8_t>(d);
    STATUS_EQUAL(Status::kMalformed, decode_emcy(with_dlc(encode_emcy(1, Emcy{}), dlc), node, e));
    STATUS_EQUAL(Status::kMalformed,
                 decode_sdo_response(with_dlc(raw(0x581, {0x60, 0, 0, 0, 0, 0, 0, 0}), dlc), node, m));
    STATUS_EQUAL(Status::kMalformed,
                 decode_sdo_request(with_dlc(raw(0x601, {0x40, 0, 0, 0, 0, 0, 0, 0}), dlc), node, m));
  }
  STATUS_EQUAL(Status::kMalformed,
               decode_heartbeat(with_dlc(encode_heartbeat(1, NmtState::kOperational), 0), node, st));
  STATUS_EQUAL(Status::kMalformed,
               decode_heartbeat(with_dlc(encode_heartbeat(1, NmtState::kOperational), 2), node, st));
  STATUS_EQUAL(Status::kMalformed, decode_heartbeat(raw(0x701, {0x06}), node, st));  // no such state
  STATUS_EQUAL(Status::kMalformed, decode_sync(raw(0x080, {0x01})));
  STATUS_EQUAL(Status::kMalformed, decode_nmt(raw(0x000, {0x01}), cmd, node));
  STATUS_EQUAL(Status::kMalformed, decode_nmt(raw(0x000, {0x03, 0x01}), cmd, node));  // unknown command
  STATUS_EQUAL(Status::kMalformed, decode_nmt(raw(0x000, {0x01, 0x80}), cmd, node));  // node 128
  // A remote request or an extended id is never a PDO.
  Frame rtr = tpdo;
  rtr.remote = true;
  STATUS_EQUAL(Status::kMalformed, decode_tpdo1(rtr, node, tp));
  Frame ext = tpdo;
  ext.extended = true;
  STATUS_EQUAL(Status::kMalformed, decode_tpdo1(ext, node, tp));
  // Node 0 is not a node.
  STATUS_EQUAL(Status::kMalformed, decode_tpdo1(raw(0x180, {0, 0, 0, 0, 0, 0}), node, tp));
}

TEST(CanopenCodec, ClassifiesThePredefinedConnectionSet) {
  CHECK(classify(0x000).kind == FrameKind::kNmt);
  CHECK(classify(0x080).kind == FrameKind::kSync);
  CHECK(classify(0x081).kind == FrameKind::kEmcy);
  CHECK(classify(0x0FF).kind == FrameKind::kEmcy);
  LONGS_EQUAL(127, classify(0x0FF).node);
  CHECK(classify(0x182).kind == FrameKind::kTpdo1);
  LONGS_EQUAL(2, classify(0x182).node);
  CHECK(classify(0x203).kind == FrameKind::kRpdo1);
  CHECK(classify(0x581).kind == FrameKind::kSdoResponse);
  CHECK(classify(0x601).kind == FrameKind::kSdoRequest);
  CHECK(classify(0x703).kind == FrameKind::kHeartbeat);
  CHECK(classify(0x280).kind == FrameKind::kOther);  // TPDO2 of node 0: not a node
  CHECK(classify(0x281).kind == FrameKind::kOther);  // TPDO2: not used on this bus
  CHECK(classify(0x700).kind == FrameKind::kOther);
  CHECK(classify(0x800).kind == FrameKind::kOther);
}

TEST(CanopenCodec, StatuswordTableOfCia402) {
  // (statusword, state) from CiA 402-2 table 30, with bits outside the pattern set
  // (bit 4 voltage, bit 7 warning, bit 9 remote, bit 10 target reached).
  struct Row {
    std::uint16_t sw;
    PowerState s;
  };
  const Row rows[] = {
      {0x0000, PowerState::kNotReadyToSwitchOn},
      {0x06B0, PowerState::kNotReadyToSwitchOn},
      {0x0040, PowerState::kSwitchOnDisabled},
      {0x0670, PowerState::kSwitchOnDisabled},
      {0x0021, PowerState::kReadyToSwitchOn},
      {0x0231, PowerState::kReadyToSwitchOn},
      {0x0023, PowerState::kSwitchedOn},
      {0x0233, PowerState::kSwitchedOn},
      {0x0027, PowerState::kOperationEnabled},
      {0x0637, PowerState::kOperationEnabled},
      {0x0007, PowerState::kQuickStopActive},
      {0x0217, PowerState::kQuickStopActive},
      {0x000F, PowerState::kFaultReactionActive},
      {0x023F, PowerState::kFaultReactionActive},
      {0x0008, PowerState::kFault},
      {0x0238, PowerState::kFault},
      {0x0001, PowerState::kUnknown},
      {0x0025, PowerState::kUnknown},
  };
  for (const Row& r : rows) {
    STRCMP_EQUAL(to_string(r.s), to_string(decode_statusword(r.sw)));
  }
}

// ---- Receive filters: each admits exactly one frame, of its function and node ----

TEST_GROUP(CanopenFilters){
    // Every frame a filter admits, over all 2048 standard and, as a sample, the
    // same 2048 low ids as extended frames: it must be exactly `id`, standard.
    static void check_admits_only(const can::Filter& filter, std::uint32_t id){std::uint32_t admitted = 0;
for (std::uint32_t i = 0; i <= 0x7FFU; ++i) {
  Frame f;
  f.id = i;
  if (filter.admits(f)) {
    LONGS_EQUAL(id, i);
    ++admitted;
  }
  f.extended = true;
  CHECK_FALSE(filter.admits(f));
  f.id = i | 0x1000U;  // an extended id whose low 11 bits are i
  CHECK_FALSE(filter.admits(f));
}
LONGS_EQUAL(1, admitted);
// A remote frame with the same id passes like a data frame.
Frame rtr;
rtr.id = id;
rtr.remote = true;
CHECK(filter.admits(rtr));
}
}
;

TEST(CanopenFilters, MasterTakesTpdo1EmcySdoResponseAndHeartbeatOfEachNode) {
  // CiA 301 predefined connection set, written out: 0x180 TPDO1, 0x080 EMCY,
  // 0x580 SDO server -> client, 0x700 NMT error control, each + node id.
  const std::array<std::uint8_t, 3> node_sets[] = {{1, 2, 3}, {5, 64, 127}};
  for (const auto& ids : node_sets) {
    const auto filters = master_receive_filters(ids);
    LONGS_EQUAL(12, filters.size());
    for (std::size_t n = 0; n < ids.size(); ++n) {
      const std::uint32_t expected[] = {0x180U + ids[n], 0x080U + ids[n], 0x580U + ids[n], 0x700U + ids[n]};
      const FrameKind kinds[] = {FrameKind::kTpdo1, FrameKind::kEmcy, FrameKind::kSdoResponse, FrameKind::kHeartbeat};
      for (std::size_t k = 0; k < 4; ++k) {
        const can::Filter& f = filters[4 * n + k];
        check_admits_only(f, expected[k]);
        // ...and the codec reads that id as the same function of the same node.
        const CobId c = classify(expected[k]);
        LONGS_EQUAL(static_cast<int>(kinds[k]), static_cast<int>(c.kind));
        LONGS_EQUAL(ids[n], c.node);
      }
    }
  }
}

TEST(CanopenFilters, MasterFiltersPassNothingOfTheMastersOwnOrOfOtherNodes) {
  const auto filters = master_receive_filters(std::array<std::uint8_t, 3>{1, 2, 3});
  // What the master sends (NMT, SYNC, RPDO1, SDO requests) and node 4's frames.
  for (const std::uint32_t id : {0x000U, 0x080U, 0x201U, 0x601U, 0x184U, 0x084U, 0x584U, 0x704U}) {
    Frame f;
    f.id = id;
    for (const can::Filter& filter : filters) CHECK_FALSE(filter.admits(f));
  }
}

TEST(CanopenFilters, DriveTakesNmtSyncAndItsOwnRpdo1AndSdoRequests) {
  for (const std::uint8_t node : {std::uint8_t{1}, std::uint8_t{42}, std::uint8_t{127}}) {
    const auto filters = drive_receive_filters(node);
    LONGS_EQUAL(4, filters.size());
    check_admits_only(filters[0], 0x000U);         // NMT, to every node or to this one
    check_admits_only(filters[1], 0x080U);         // SYNC
    check_admits_only(filters[2], 0x200U + node);  // RPDO1
    check_admits_only(filters[3], 0x600U + node);  // SDO client -> server
    LONGS_EQUAL(static_cast<int>(FrameKind::kRpdo1), static_cast<int>(classify(0x200U + node).kind));
    LONGS_EQUAL(static_cast<int>(FrameKind::kSdoRequest), static_cast<int>(classify(0x600U + node).kind));
  }
}

TEST(CanopenFilters, AreCompileTimeConstants) {
  // Usable where a backend takes its filters at build time (a bare-metal CAN controller).
  constexpr auto filters = drive_receive_filters(3);
  static_assert(filters[2].id == 0x203U && filters[2].mask == 0x7FFU && !filters[2].extended, "RPDO1 of node 3");
  constexpr auto master = master_receive_filters(std::array<std::uint8_t, 3>{1, 2, 3});
  static_assert(master[11].id == 0x703U, "heartbeat of node 3 comes last");
  LONGS_EQUAL(0x203, filters[2].id);
}

TEST_GROUP(CanopenUnits){};

TEST(CanopenUnits, CountsToJointRadiansThroughTheGear) {
  CountConverter u;
  STATUS_EQUAL(Status::kOk, u.configure(DriveParams{}));
  // One motor revolution (131072 counts) is a tenth of a joint turn: 36 degrees.
  DOUBLES_EQUAL(36.0 * kDegToRad, u.counts_to_rad(131072), 1e-15);
  DOUBLES_EQUAL(2.0 * kPi, u.counts_to_rad(1310720), 1e-14);
  DOUBLES_EQUAL(-kPi / 2.0, u.counts_to_rad(-327680), 1e-15);
  // Beyond the 32-bit range: 2^31 counts = 1638.4 joint turns.
  DOUBLES_EQUAL(1638.4 * 2.0 * kPi, u.counts_to_rad(std::int64_t{1} << 31), 1e-9);
  std::int32_t c = 0;
  // 1 rad/s joint = 1310720 / 2 pi counts/s = 208607.567..., to nearest.
  STATUS_EQUAL(Status::kOk, u.rad_s_to_counts_s(1.0, c));
  LONGS_EQUAL(208608, c);
  STATUS_EQUAL(Status::kOk, u.rad_s_to_counts_s(-0.5, c));
  LONGS_EQUAL(-104304, c);
  STATUS_EQUAL(Status::kOk, u.rad_s_to_counts_s(15.0, c));
  LONGS_EQUAL(3129114, c);
  STATUS_EQUAL(Status::kOk, u.rad_s_to_counts_s(1e9, c));
  LONGS_EQUAL(INT32_MAX, c);
  STATUS_EQUAL(Status::kOk, u.rad_s_to_counts_s(-1e9, c));
  LONGS_EQUAL(INT32_MIN, c);
  c = 77;
  STATUS_EQUAL(Status::kInvalidArgument, u.rad_s_to_counts_s(std::nan(""), c));
  STATUS_EQUAL(Status::kInvalidArgument, u.rad_s_to_counts_s(std::numeric_limits<double>::infinity(), c));
  LONGS_EQUAL(77, c);
  DOUBLES_EQUAL(2.0 * kPi, u.counts_s_to_rad_s(1310720), 1e-14);

  DriveParams bad;
  bad.gear_ratio = 0.0;
  STATUS_EQUAL(Status::kInvalidArgument, u.configure(bad));
  bad = DriveParams{};
  bad.encoder_counts_per_motor_rev = std::nan("");
  STATUS_EQUAL(Status::kInvalidArgument, u.configure(bad));
}

TEST(CanopenUnits, PositionUnwrapsAcrossThe32BitLimitBothWays) {
  PositionUnwrapper w;
  CHECK(w.update(2147483640) == 2147483640LL);
  // +10 counts: the wire value wraps to -2147483646.
  CHECK(w.update(-2147483646) == 2147483650LL);
  CHECK(w.update(INT32_MIN) == 2147483648LL);
  CHECK(w.update(INT32_MAX) == 2147483647LL);  // back below the limit
  CHECK(w.update(INT32_MIN + 2) == 2147483650LL);
  CHECK(w.update(INT32_MAX - 6) == 2147483641LL);
  // The negative limit, downwards: -2147483640 - 10.
  PositionUnwrapper n;
  CHECK(n.update(-2147483640) == -2147483640LL);
  CHECK(n.update(2147483646) == -2147483650LL);
  CHECK(n.update(-2147483639) == -2147483639LL);
}

TEST(CanopenUnits, PositionUnwrapFollowsA64BitWalkOverManyWraps) {
  // Reference: a 64-bit walk (drift and a deterministic wobble, steps below
  // 2^31), sent as its low 32 bits, as a drive does.
  PositionUnwrapper w;
  std::int64_t truth = -123456789;
  std::uint64_t lcg = 12345;
  int wraps = 0;
  std::int64_t last_turn = 0;
  for (int i = 0; i < 5000; ++i) {
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    const auto noise = static_cast<std::int64_t>(lcg >> 40) - (std::int64_t{1} << 23);
    truth += (i < 2500 ? 40000000 : -60000000) + noise;
    const auto low = static_cast<std::uint32_t>(static_cast<std::uint64_t>(truth) & 0xFFFFFFFFULL);
    const std::int32_t raw = low < 0x80000000U
                                 ? static_cast<std::int32_t>(low)
                                 : static_cast<std::int32_t>(static_cast<std::int64_t>(low) - (std::int64_t{1} << 32));
    // The wire value wraps where truth crosses 2^31 + k 2^32.
    const std::int64_t turn = (truth + (std::int64_t{1} << 31)) >> 32;
    if (i > 0 && turn != last_turn) {
      ++wraps;
    }
    last_turn = turn;
    const std::int64_t got = w.update(raw);
    if (got != truth) {
      FAIL("unwrapped position differs from the 64-bit reference");
    }
  }
  CHECK(wraps >= 20);  // the walk really crossed the limit many times
}

TEST_GROUP(CanopenBusLoad){};

TEST(CanopenBusLoad, SharesOfTheBitrate) {
  DOUBLES_EQUAL(0.65, bus_load(650, 1000000, 0.001), 1e-15);
  DOUBLES_EQUAL(1.3, bus_load(650, 500000, 0.001), 1e-15);
  DOUBLES_EQUAL(0.0, bus_load(650, 0, 0.001), 0.0);
  DOUBLES_EQUAL(0.0, bus_load(650, 1000000, 0.0), 0.0);
  const Frame frames[] = {encode_sync(), encode_tpdo1(1, Tpdo1{0x237, 0})};
  LONGS_EQUAL(can::frame_bits_on_wire(frames[0]) + can::frame_bits_on_wire(frames[1]), frames_bits_on_wire(frames, 2));
  // A SYNC (no data) is at least SOF..EOF + IFS = 47 bits, plus its stuff bits.
  CHECK(frames_bits_on_wire(frames, 1) >= 47);
  CHECK(frames_bits_on_wire(frames, 1) <= 47 + 8);
}

// ---- SDO client against a scripted server on the in-memory bus ----

TEST_GROUP(CanopenSdoClient) {
  can::MemoryBus* bus = nullptr;
  can::CanBus* client_end = nullptr;
  can::CanBus* server_end = nullptr;
  SdoClient client;

  void setup() override {
    bus = new can::MemoryBus(16);
    client_end = &bus->attach();
    server_end = &bus->attach();
    client.configure(5, 10000);
  }
  void teardown() override { delete bus; }

  Frame server_takes() {
    Frame f;
    STATUS_EQUAL(Status::kOk, server_end->receive(f));
    return f;
  }
  void server_replies(std::initializer_list<int> bytes) {
    STATUS_EQUAL(Status::kOk, server_end->send(raw(0x585, bytes)));
  }
  // The master's receive path: decode the response, give it to the client.
  bool client_takes() {
    Frame f;
    STATUS_EQUAL(Status::kOk, client_end->receive(f));
    std::uint8_t node = 0;
    SdoMessage m;
    STATUS_EQUAL(Status::kOk, decode_sdo_response(f, node, m));
    LONGS_EQUAL(5, node);
    return client.on_response(m);
  }
};

TEST(CanopenSdoClient, ExpeditedDownload) {
  STATUS_EQUAL(Status::kOk, client.start_download(*client_end, 1000, 0x1017, 0, 10, 2));
  CHECK(client.state() == SdoState::kWaiting);
  check_bytes(server_takes(), 0x605, {0x2B, 0x17, 0x10, 0x00, 0x0A, 0x00, 0x00, 0x00});
  // One transfer at a time.
  STATUS_EQUAL(Status::kNotReady, client.start_upload(*client_end, 1000, 0x1017, 0));
  server_replies({0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0});
  CHECK(client_takes());
  CHECK(client.poll(*client_end, 2000) == SdoState::kDone);
  // Done until cleared.
  STATUS_EQUAL(Status::kNotReady, client.start_upload(*client_end, 2000, 0x1017, 0));
  client.clear();
  CHECK(client.state() == SdoState::kIdle);
}

TEST(CanopenSdoClient, ExpeditedUpload) {
  STATUS_EQUAL(Status::kOk, client.start_upload(*client_end, 0, 0x6064, 0));
  check_bytes(server_takes(), 0x605, {0x40, 0x64, 0x60, 0x00, 0, 0, 0, 0});
  // A response for another object answers nothing.
  server_replies({0x43, 0x41, 0x60, 0x00, 1, 2, 3, 4});
  CHECK_FALSE(client_takes());
  CHECK(client.state() == SdoState::kWaiting);
  // A download confirmation is not an upload's answer either.
  server_replies({0x60, 0x64, 0x60, 0x00, 0, 0, 0, 0});
  CHECK_FALSE(client_takes());
  server_replies({0x43, 0x64, 0x60, 0x00, 0x78, 0x56, 0x34, 0x12});
  CHECK(client_takes());
  CHECK(client.state() == SdoState::kDone);
  LONGS_EQUAL(0x12345678, client.value());
  LONGS_EQUAL(4, client.value_size());
}

TEST(CanopenSdoClient, AbortFromTheServer) {
  STATUS_EQUAL(Status::kOk, client.start_download(*client_end, 0, 0x6060, 0, 3, 1));
  (void)server_takes();
  server_replies({0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06});
  CHECK(client_takes());
  CHECK(client.poll(*client_end, 1) == SdoState::kAborted);
  LONGS_EQUAL(kAbortValueRange, client.abort_code());
}

TEST(CanopenSdoClient, TimeoutSendsTheTimeoutAbort) {
  STATUS_EQUAL(Status::kOk, client.start_download(*client_end, 5000, 0x6060, 0, 9, 1));
  (void)server_takes();
  CHECK(client.poll(*client_end, 5000 + 9999) == SdoState::kWaiting);
  Frame f;
  STATUS_EQUAL(Status::kWouldBlock, server_end->receive(f));
  CHECK(client.poll(*client_end, 5000 + 10000) == SdoState::kTimedOut);
  check_bytes(server_takes(), 0x605, {0x80, 0x60, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05});
  // A late answer no longer counts.
  server_replies({0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0});
  CHECK_FALSE(client_takes());
  CHECK(client.state() == SdoState::kTimedOut);
}

TEST(CanopenSdoClient, RefusedSendLeavesTheClientIdle) {
  bus->force_bus_off(*static_cast<can::MemoryBus::Endpoint*>(client_end), true);
  STATUS_EQUAL(Status::kBusOff, client.start_download(*client_end, 0, 0x6060, 0, 9, 1));
  CHECK(client.state() == SdoState::kIdle);
  STATUS_EQUAL(Status::kInvalidArgument, client.start_download(*client_end, 0, 0x6060, 0, 9, 0));
}
