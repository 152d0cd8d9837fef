#include "platform/linux/drive_probe.hpp"

#include <cstdio>
#include <string>

#include "drivers/canopen/codec.hpp"
#include "drivers/canopen/sdo_client.hpp"

namespace robotenis::platform {
namespace {

constexpr std::uint32_t kProfileMask = 0xFFFFU;

/// Frames until the client's transfer is over (done, aborted or timed out).
canopen::SdoState run_transfer(can::CanBus& bus, canopen::SdoClient& client, std::uint8_t node,
                               const std::function<std::uint64_t()>& now_us, const std::function<void()>& wait) {
  while (true) {
    can::Frame f;
    while (bus.receive(f) == Status::kOk) {
      const canopen::CobId id = canopen::classify(f.id);
      if (id.kind != canopen::FrameKind::kSdoResponse || id.node != node) continue;  // heartbeats, boot-ups
      std::uint8_t from = 0;
      canopen::SdoMessage m;
      if (canopen::decode_sdo_response(f, from, m) == Status::kOk) (void)client.on_response(m);
    }
    const canopen::SdoState s = client.poll(bus, now_us());
    if (s != canopen::SdoState::kWaiting) return s;
    wait();
  }
}

PreflightItem probe_one(can::CanBus& bus, std::uint8_t node, const std::function<std::uint64_t()>& now_us,
                        const std::function<void()>& wait, const DriveProbeOptions& o) {
  PreflightItem it;
  it.name = "drive node " + std::to_string(node);
  canopen::SdoClient client;
  client.configure(node, o.sdo_timeout_us);
  const Status st = client.start_upload(bus, now_us(), canopen::kObjDeviceType, 0);
  if (st != Status::kOk) {
    it.detail = std::string("the SDO request could not be sent: ") + to_string(st);
    it.fix = "check that the interface is up and not bus-off";
    return it;
  }
  const canopen::SdoState s = run_transfer(bus, client, node, now_us, wait);
  char text[128];
  if (s == canopen::SdoState::kDone) {
    const std::uint32_t type = client.value();
    it.pass = (type & kProfileMask) == kCia402Profile;
    (void)std::snprintf(text, sizeof text, "device type 0x%08X (profile %u)", static_cast<unsigned>(type),
                        static_cast<unsigned>(type & kProfileMask));
    it.detail = text;
    if (!it.pass) it.fix = "this node is not a CiA 402 drive: check the node ids in the robot file ([can] node_ids)";
  } else if (s == canopen::SdoState::kAborted) {
    (void)std::snprintf(text, sizeof text, "SDO read of 0x1000 aborted (abort code 0x%08X)",
                        static_cast<unsigned>(client.abort_code()));
    it.detail = text;
    it.fix = "the node answers but refuses 0x1000: check that it is a CiA 402 drive";
  } else {
    it.detail = "no answer to an SDO read of 0x1000";
    it.fix = "check the drive's power, its node id (robot file [can] node_ids), bit rate and the cabling";
  }
  return it;
}

}  // namespace

std::vector<PreflightItem> probe_drives(can::CanBus& bus, const std::array<std::uint8_t, kNumArms>& nodes,
                                        const std::function<std::uint64_t()>& now_us, const std::function<void()>& wait,
                                        const DriveProbeOptions& options) {
  std::vector<PreflightItem> items;
  for (const std::uint8_t node : nodes) {
    // Pre-operational: SDO works, no PDO runs, nothing can be enabled. A refused send shows in the SDO item.
    (void)bus.send(canopen::encode_nmt(canopen::NmtCommand::kEnterPreOperational, node));
  }
  for (const std::uint8_t node : nodes) items.push_back(probe_one(bus, node, now_us, wait, options));
  return items;
}

}  // namespace robotenis::platform
