#include "platform/linux/preflight.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

namespace robotenis::platform {
namespace {

constexpr std::size_t kMaxIfaceName = 15;
constexpr std::size_t kMaxIpAnswer = 1U << 16;

std::string read_first_line(const std::string& path, bool& ok) {
  std::ifstream f(path);
  std::string line;
  ok = static_cast<bool>(std::getline(f, line));
  return line;
}

PreflightItem item(std::string name, bool pass, std::string detail, std::string fix) {
  PreflightItem i;
  i.name = std::move(name);
  i.pass = pass;
  i.detail = std::move(detail);
  if (!pass) i.fix = std::move(fix);
  return i;
}

bool valid_iface(const std::string& s) {
  if (s.empty() || s.size() > kMaxIfaceName) return false;
  for (const char c : s) {
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

/// True when `cpu` is in a kernel CPU list such as "1,3-5" (an empty list holds none).
bool in_cpu_list(const std::string& list, int cpu) {
  std::stringstream ss(list);
  std::string part;
  while (std::getline(ss, part, ',')) {
    int lo = 0, hi = 0;
    if (std::sscanf(part.c_str(), "%d-%d", &lo, &hi) == 2) {
      if (cpu >= lo && cpu <= hi) return true;
    } else if (std::sscanf(part.c_str(), "%d", &lo) == 1 && lo == cpu) {
      return true;
    }
  }
  return false;
}

}  // namespace

std::string query_ip_link(const std::string& iface) {
  if (!valid_iface(iface)) return "";
  const std::string cmd = "ip -details -json link show dev " + iface + " 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return "";
  std::string out;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0 && out.size() < kMaxIpAnswer) out.append(buf, n);
  (void)::pclose(p);
  return out;
}

PreflightItem check_realtime_kernel(const std::string& sys_root) {
  bool ok = false;
  const std::string v = read_first_line(sys_root + "/kernel/realtime", ok);
  const bool rt = ok && v == "1";
  return item("PREEMPT_RT kernel", rt,
              rt ? "/sys/kernel/realtime is 1" : "not a PREEMPT_RT kernel (no /sys/kernel/realtime)",
              "boot a real-time kernel: apt install linux-image-rt-arm64 (or -rt-amd64), then reboot into it");
}

std::vector<PreflightItem> check_can_link(const std::string& iface, const CanLinkInfo& link, std::uint32_t bitrate) {
  std::vector<PreflightItem> items;
  const std::string up_cmd = "ip link set " + iface + " up type can bitrate " + std::to_string(bitrate) +
                             " restart-ms 100 (the package's robotenis-can@" + iface + ".service does it at boot)";
  items.push_back(item(
      "CAN interface " + iface, link.exists,
      link.exists ? "exists (" + (link.kind.empty() ? std::string("no kind") : link.kind) + ")" : "no such interface",
      "check the CAN adapter's driver or device-tree overlay (dmesg | grep -i can); "
      "for a bench without drives: ip link add dev " +
          iface + " type vcan"));
  if (!link.exists) return items;
  items.push_back(item(iface + " is up", link.up, link.up ? "up" : "down", up_cmd));
  if (link.kind == "vcan") {
    items.push_back(item(iface + " bit rate", true, "virtual CAN: no bit timing, no error states", ""));
    return items;
  }
  const bool is_can = link.kind == "can";
  items.push_back(item(iface + " bit rate", is_can && link.bitrate == bitrate,
                       is_can ? std::to_string(link.bitrate) + " bit/s (wanted " + std::to_string(bitrate) + ")"
                              : "not a CAN link (kind '" + link.kind + "')",
                       "ip link set " + iface + " down; " + up_cmd));
  const bool healthy = link.state == "ERROR-ACTIVE" || link.state == "ERROR-WARNING";
  items.push_back(
      item(iface + " controller state", is_can && healthy, link.state.empty() ? "unknown" : link.state,
           link.state == "BUS-OFF"
               ? "bus-off: check wiring and the 120 ohm terminations, then ip link set " + iface + " type can restart"
               : "error-passive or stopped: check wiring, terminations and bit rate"));
  items.push_back(
      item(iface + " bus-off recovery", link.restart_ms > 0,
           "restart-ms " + std::to_string(link.restart_ms) + (link.restart_ms > 0 ? "" : " (no automatic recovery)"),
           "ip link set " + iface + " down; " + up_cmd));
  return items;
}

std::vector<PreflightItem> check_realtime_permissions(const RealtimeRequest& req) {
  std::vector<PreflightItem> items;
  if (req.fifo_priority > 0) {
    int rc = 0;
    // A thread of its own, so that the check leaves this process's scheduling as it was.
    std::thread probe([&] {
      sched_param sp{};
      sp.sched_priority = req.fifo_priority;
      rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    });
    probe.join();
    items.push_back(item("SCHED_FIFO priority " + std::to_string(req.fifo_priority), rc == 0,
                         rc == 0 ? "permitted" : std::string("refused: ") + std::strerror(rc),
                         "run as root or under the package's service (LimitRTPRIO=99), or allow the user: "
                         "'robotenis - rtprio 99' in /etc/security/limits.d/robotenis.conf"));
  }
  if (req.lock_memory) {
    const bool locked = ::mlockall(MCL_CURRENT) == 0;
    const int err = errno;
    if (locked) (void)::munlockall();
    items.push_back(item("memory locking", locked,
                         locked ? "mlockall permitted" : std::string("refused: ") + std::strerror(err),
                         "run under the package's service (LimitMEMLOCK=infinity), or allow the user: "
                         "'robotenis - memlock unlimited' in /etc/security/limits.d/robotenis.conf"));
  }
  return items;
}

PreflightItem check_cpu_isolation(const std::string& sys_root, int cpu) {
  if (cpu < 0) return item("CPU isolation", true, "not configured (no CPU pinning asked for)", "");
  bool ok = false;
  const std::string list = read_first_line(sys_root + "/devices/system/cpu/isolated", ok);
  const bool isolated = ok && in_cpu_list(list, cpu);
  return item("CPU " + std::to_string(cpu) + " isolated", isolated,
              "isolated CPUs: '" + (ok ? list : std::string("unknown")) + "'",
              "add isolcpus=" + std::to_string(cpu) + " nohz_full=" + std::to_string(cpu) +
                  " to the kernel command line (e.g. /boot/firmware/cmdline.txt), then reboot");
}

bool all_pass(const std::vector<PreflightItem>& items) {
  for (const PreflightItem& i : items)
    if (!i.pass) return false;
  return true;
}

std::string format_preflight(const std::vector<PreflightItem>& items) {
  std::string out;
  for (const PreflightItem& i : items) {
    out += (i.pass ? "[ ok ] " : "[FAIL] ") + i.name + ": " + i.detail + "\n";
    if (!i.pass && !i.fix.empty()) out += "       fix: " + i.fix + "\n";
  }
  return out;
}

}  // namespace robotenis::platform
