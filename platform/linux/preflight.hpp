// The board's preflight check (robotenis-fw --preflight): what a Linux board
// needs before the first motion, each item with pass/fail and, when it fails,
// the fix. The OS-facing probes read from roots that tests can replace (a fake
// /sys tree, a recorded `ip -details -json link show` answer).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "platform/linux/realtime.hpp"

namespace robotenis::platform {

struct PreflightItem {
  std::string name;  // e.g. "PREEMPT_RT kernel"
  bool pass = false;
  std::string detail;  // what was found
  std::string fix;     // what to do when it failed (empty when it passed)
};

/// What `ip -details -json link show dev IFACE` says of a CAN interface.
struct CanLinkInfo {
  bool exists = false;
  bool up = false;
  std::string kind;           // "can", "vcan", ... ("" when ip reports no kind)
  std::uint32_t bitrate = 0;  // 0 when the link has no bit timing (vcan)
  std::string state;          // "ERROR-ACTIVE", "ERROR-WARNING", "ERROR-PASSIVE", "BUS-OFF", ... ("" for vcan)
  std::uint32_t restart_ms = 0;
};

/// Runs `ip -details -json link show dev IFACE` (iproute2): its answer, or ""
/// (no such interface, not an interface name, no ip). The programs parse it
/// (tools/fw/ip_link.hpp: JSON is a library of the programs').
std::string query_ip_link(const std::string& iface);

/// The kernel: PREEMPT_RT (`<sys_root>/kernel/realtime` reads 1).
PreflightItem check_realtime_kernel(const std::string& sys_root);
/// The CAN interface: exists, is up, is a CAN link at `bitrate` and not bus-off.
/// A vcan interface passes the bitrate and state checks (it has neither), and says so.
std::vector<PreflightItem> check_can_link(const std::string& iface, const CanLinkInfo& link, std::uint32_t bitrate);
/// SCHED_FIFO at `priority` and mlockall are permitted: tried for real on a
/// short-lived thread (priority) and undone at once (memory locking).
std::vector<PreflightItem> check_realtime_permissions(const RealtimeRequest& req);
/// CPU isolation: with `cpu` >= 0, that CPU is in `<sys_root>/devices/system/cpu/isolated`
/// (isolcpus=); an item that passes with "not configured" for cpu < 0.
PreflightItem check_cpu_isolation(const std::string& sys_root, int cpu);

/// All items passed.
bool all_pass(const std::vector<PreflightItem>& items);
/// The report: one line per item ("[ ok ]" / "[FAIL]", name, detail) and the fix under each failure.
std::string format_preflight(const std::vector<PreflightItem>& items);

}  // namespace robotenis::platform
