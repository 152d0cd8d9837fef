#include "tools/fw/board_checks.hpp"

#include "tools/fw/ip_link.hpp"

#include <time.h>

#include <cstdio>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "config/robot_file.hpp"
#include "drivers/can/socketcan_bus.hpp"
#include "drivers/canopen/codec.hpp"
#include "platform/linux/drive_probe.hpp"
#include "platform/linux/latency_test.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/preflight.hpp"
#include "tools/cli/cli_common.hpp"
#include "tools/cli/cli_main.hpp"

namespace robotenis::tools {
namespace {

constexpr std::uint64_t kNsPerUs = 1000;
constexpr long kPollNs = 1000000;  // 1 ms between polls of the drive probe

platform::RealtimeRequest realtime_of(const BoardCheckOptions& o) {
  platform::RealtimeRequest r;
  r.fifo_priority = o.priority;
  r.cpu = o.cpu;
  return r;
}

Result<void> write_latency_json(const std::string& path, const platform::LatencyReport& r) {
  if (path.empty()) return {};
  const nlohmann::ordered_json j{{"min_us", r.min_us},
                                 {"p50_us", r.p50_us},
                                 {"p99_us", r.p99_us},
                                 {"p999_us", r.p999_us},
                                 {"max_us", r.max_us},
                                 {"samples", r.samples},
                                 {"overruns", r.overruns},
                                 {"budget_max_us", r.budget.max_us},
                                 {"budget_p999_us", r.budget.p999_us},
                                 {"pass", r.pass}};
  std::ofstream f(path);
  f << j.dump(2) << "\n";
  if (!f) return make_error(Status::kIoError, "--json: cannot write '%s'", path.c_str());
  return {};
}

/// The drives on `iface`: put in Pre-operational and asked for their device type.
std::vector<platform::PreflightItem> probe(const std::string& iface, const RobotParams& params) {
  Result<std::unique_ptr<can::SocketCanBus>> bus =
      can::SocketCanBus::open(iface.c_str(), canopen::master_receive_filters(params.can.node_ids));
  if (!bus.ok()) {
    platform::PreflightItem i;
    i.name = "drives";
    i.detail = std::string("cannot open ") + iface + ": " + bus.error().what;
    i.fix = "bring the interface up first (see the items above)";
    return {i};
  }
  const auto now_us = [] { return platform::monotonic_now_ns() / kNsPerUs; };
  const auto wait = [] {
    const timespec ts{0, kPollNs};
    (void)::nanosleep(&ts, nullptr);
  };
  return platform::probe_drives(**bus, params.can.node_ids, now_us, wait);
}

}  // namespace

Result<int> run_latency_test_mode(const BoardCheckOptions& o) {
  ROBOTENIS_TRY(check_output_file(o.json, "--json"));
  platform::LatencyTestOptions lo;
  lo.seconds = o.seconds;
  lo.realtime = realtime_of(o);
  platform::install_stop_signals();
  std::vector<std::string> warnings;
  ROBOTENIS_ASSIGN_OR_RETURN(const platform::LatencyReport r, platform::run_latency_test(lo, warnings));
  for (const std::string& w : warnings) std::fprintf(stderr, "robotenis-fw: warning: %s\n", w.c_str());
  std::printf("robotenis-fw: latency test, %.0f s of the 1 ms loop (priority %d, CPU %d)\n%s", o.seconds, o.priority,
              o.cpu, platform::format_report(r).c_str());
  ROBOTENIS_TRY(write_latency_json(o.json, r));
  return r.pass ? 0 : kExitFailure;
}

Result<int> run_preflight_mode(const BoardCheckOptions& o, bool advisory) {
  std::vector<platform::PreflightItem> items;
  const Result<RobotParams> params = config::load_robot(o.robot);
  platform::PreflightItem robot;
  robot.name = "robot file";
  robot.pass = params.ok();
  robot.detail = params.ok() ? (o.robot.empty() ? "the reference robot" : o.robot) : params.error().what;
  if (!robot.pass) robot.fix = "correct the file (the error names the entry), or give --robot";
  items.push_back(robot);
  items.push_back(platform::check_realtime_kernel("/sys"));
  const platform::RealtimeRequest rt = realtime_of(o);
  for (platform::PreflightItem& i : platform::check_realtime_permissions(rt)) items.push_back(std::move(i));
  items.push_back(platform::check_cpu_isolation("/sys", o.cpu));
  const RobotParams p = params.ok() ? *params : RobotParams{};
  const platform::CanLinkInfo link = parse_ip_link_json(platform::query_ip_link(o.iface));
  const std::vector<platform::PreflightItem> can_items = platform::check_can_link(o.iface, link, p.can.bitrate_bps);
  items.insert(items.end(), can_items.begin(), can_items.end());
  if (platform::all_pass(can_items)) {
    for (platform::PreflightItem& i : probe(o.iface, p)) items.push_back(std::move(i));
  }
  const bool pass = platform::all_pass(items);
  std::printf("robotenis-fw: preflight on %s\n%s%s\n", o.iface.c_str(), platform::format_preflight(items).c_str(),
              pass ? "preflight: every check passed" : "preflight: FAILED (see the fixes above)");
  return pass || advisory ? 0 : kExitFailure;
}

}  // namespace robotenis::tools
