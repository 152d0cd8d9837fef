// The preflight's look at the drives: each node is put in Pre-operational (NMT;
// nothing is enabled, no PDO runs) and asked for its device type (SDO upload of
// 0x1000:00). A CiA 402 drive answers with profile 402 in the low 16 bits.
// Time and waiting come from the caller, so a test can run it against the
// simulated drives on a memory bus.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "drivers/can/can_bus.hpp"
#include "params/robot_params.hpp"
#include "platform/linux/preflight.hpp"

namespace robotenis::platform {

/// The CiA 402 device profile number, in the low 16 bits of object 0x1000.
inline constexpr std::uint32_t kCia402Profile = 402;

struct DriveProbeOptions {
  std::uint64_t sdo_timeout_us = 100000;  // per node
};

/// One item per node: answered, and a CiA 402 device. `now_us()` is the clock;
/// `wait()` lets time pass between polls (a sleep, or a simulation step).
std::vector<PreflightItem> probe_drives(can::CanBus& bus, const std::array<std::uint8_t, kNumArms>& nodes,
                                        const std::function<std::uint64_t()>& now_us, const std::function<void()>& wait,
                                        const DriveProbeOptions& options = {});

}  // namespace robotenis::platform
