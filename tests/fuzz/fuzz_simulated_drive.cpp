// The simulated CiA 402 drive (host_sim/canopen/simulated_drive.*): arbitrary
// frames, one per process() call, on a 1 ms clock with jitter, with forged
// ones weighted toward what it serves (NMT, SYNC, its RPDO1, its SDO
// requests). Properties:
//   - it sends only its own frames (heartbeat, TPDO1, EMCY, SDO response of
//     its node id), and the codec decodes its heartbeats, EMCYs and SDO
//     responses;
//   - an 8-byte SDO request to it, pre-operational or operational, other than
//     an abort, gets exactly one response, for the same object;
//   - its statusword, decoded by the master's codec, names its own power state;
//   - it drives (velocity reference != 0) only in Operation enabled, and is
//     powered only in Operation enabled or Quick stop active; its reference is
//     finite and within what a 32-bit target velocity can ask.
#include <cmath>

#include "drivers/canopen/codec.hpp"
#include "fake_bus.hpp"
#include "fuzz_check.hpp"
#include "host_sim/canopen/simulated_drive.hpp"

namespace {

using robotenis::Status;
using robotenis::can::Frame;
using robotenis::fuzz::FakeBus;
using robotenis::fuzz::FuzzInput;
namespace co = robotenis::canopen;
namespace hs = robotenis::host_sim;

constexpr std::uint8_t kNode = 2;

Frame next_frame(FuzzInput& in) {
  Frame f;
  const std::uint8_t kind = in.u8() % 8;
  static constexpr std::uint32_t kIds[] = {co::kCobNmt, co::kCobSync, co::kCobRpdo1Base + kNode,
                                           co::kCobSdoRequestBase + kNode};
  f.id = kind < 4 ? kIds[kind] : (in.u16() & 0x7FFU);
  f.dlc = static_cast<std::uint8_t>(kind == 0 ? 2U : (kind == 1 ? 0U : (kind == 3 ? 8U : in.u8() % 9U)));
  if (in.u8() == 0xFF) f.dlc = static_cast<std::uint8_t>(in.u8() % 9);
  for (std::size_t i = 0; i < f.dlc; ++i) f.data[i] = in.u8();
  if (kind == 0 && (f.data[1] & 1U) != 0) f.data[1] = kNode;
  return f;
}

co::PowerState expected(hs::SimPowerState s) {
  switch (s) {
    case hs::SimPowerState::kNotReadyToSwitchOn: return co::PowerState::kNotReadyToSwitchOn;
    case hs::SimPowerState::kSwitchOnDisabled: return co::PowerState::kSwitchOnDisabled;
    case hs::SimPowerState::kReadyToSwitchOn: return co::PowerState::kReadyToSwitchOn;
    case hs::SimPowerState::kSwitchedOn: return co::PowerState::kSwitchedOn;
    case hs::SimPowerState::kOperationEnabled: return co::PowerState::kOperationEnabled;
    case hs::SimPowerState::kQuickStopActive: return co::PowerState::kQuickStopActive;
    case hs::SimPowerState::kFaultReactionActive: return co::PowerState::kFaultReactionActive;
    case hs::SimPowerState::kFault: return co::PowerState::kFault;
  }
  return co::PowerState::kUnknown;
}

void check_sent(const FakeBus& bus, const Frame& in, bool sdo_served) {
  std::size_t sdo_responses = 0;
  for (std::size_t k = 0; k < bus.sent_count(); ++k) {
    const Frame& f = bus.sent(k);
    const co::CobId c = co::classify(f.id);
    FUZZ_CHECK(!f.extended && !f.remote && c.node == kNode, "a frame 0x%03x not of node %u", f.id, kNode);
    std::uint8_t node = 0;
    co::NmtState st{};
    co::Emcy e;
    co::SdoMessage m;
    switch (c.kind) {
      case co::FrameKind::kHeartbeat: FUZZ_CHECK(co::decode_heartbeat(f, node, st) == Status::kOk, "heartbeat"); break;
      case co::FrameKind::kEmcy: FUZZ_CHECK(co::decode_emcy(f, node, e) == Status::kOk, "EMCY"); break;
      case co::FrameKind::kTpdo1: break;  // its length follows the mapping
      case co::FrameKind::kSdoResponse:
        FUZZ_CHECK(co::decode_sdo_response(f, node, m) == Status::kOk, "SDO response %02x", f.data[0]);
        FUZZ_CHECK(m.index == (in.data[1] | (in.data[2] << 8)) && m.subindex == in.data[3], "the response's object");
        ++sdo_responses;
        break;
      default: FUZZ_CHECK(false, "a drive sent 0x%03x", f.id);
    }
  }
  FUZZ_CHECK(sdo_responses == (sdo_served ? 1U : 0U), "%zu SDO responses, served %d", sdo_responses, sdo_served);
}

void check_state(const hs::SimulatedCia402Drive& d, double counts_per_rad) {
  const hs::SimPowerState p = d.power_state();
  FUZZ_CHECK(co::decode_statusword(d.statusword()) == expected(p), "statusword 0x%04x in %s", d.statusword(),
             hs::to_string(p));
  const double v = d.velocity_ref_rad_s();
  FUZZ_CHECK(std::isfinite(v) && std::fabs(v) * counts_per_rad <= 2147483648.0, "reference %g", v);
  if (v != 0.0) FUZZ_CHECK(p == hs::SimPowerState::kOperationEnabled, "drives in %s", hs::to_string(p));
  if (d.enabled()) {
    FUZZ_CHECK(p == hs::SimPowerState::kOperationEnabled || p == hs::SimPowerState::kQuickStopActive, "powered in %s",
               hs::to_string(p));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  FakeBus bus;
  hs::SimDriveOptions o;
  o.node_id = kNode;
  const double counts_per_rad = o.drive.encoder_counts_per_motor_rev * o.drive.gear_ratio / (2.0 * robotenis::kPi);
  hs::SimulatedCia402Drive d(bus, o);
  d.process(0);  // boots
  bus.clear_sent();
  std::uint64_t now = 0;
  while (!in.empty()) {
    const Frame f = next_frame(in);
    const hs::SimNmtState nmt = d.nmt_state();
    const bool sdo_served = f.id == co::kCobSdoRequestBase + kNode && f.dlc == 8 && (f.data[0] >> 5) != 4 &&
                            (nmt == hs::SimNmtState::kPreOperational || nmt == hs::SimNmtState::kOperational);
    (void)bus.queue(f);
    now += 1000U + in.u8() % 51U;
    bus.clear_sent();
    d.process(now);
    d.set_position_counts(static_cast<std::int64_t>(in.u32()) * (in.boolean() ? 1 : 4096));
    d.publish_feedback();
    check_sent(bus, f, sdo_served);
    check_state(d, counts_per_rad);
  }
  return 0;
}
