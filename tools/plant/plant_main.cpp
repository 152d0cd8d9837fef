// robotenis-plant: the bench peer of robotenis-fw. Three simulated CiA 402
// drives (one SocketCAN socket each) and the software plant, on a real CAN
// interface, so the firmware can be flown without a robot.
//
//   robotenis-plant --can IFACE [--robot FILE.toml] [--start X,Y,Z]
//                   [--plant-mass-scale F] [--friction-viscous B] [--friction-coulomb C]
//                   [--encoder-noise N] [--duration S] [--sync-timeout-ms T] [--json FILE]
//
// The plant advances one control period per SYNC it receives, in the same
// order as the in-process simulation (latch at SYNC k, integrate, answer with
// the position at the period's end; host_sim::PlantPeer): it runs at the
// firmware's own rate, and stands still, as if braked, while no SYNC comes.
// Heartbeats go out on time regardless. SIGINT/SIGTERM end it (exit 0).
#include <poll.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "drivers/can/socketcan_bus.hpp"
#include "drivers/canopen/codec.hpp"
#include "host_sim/drive_side.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/realtime.hpp"
#include "tools/cli/cli_common.hpp"
#include "tools/cli/cli_main.hpp"
#include "tools/cli/plant_cli.hpp"

using namespace robotenis;

namespace {

constexpr const char* kProg = "robotenis-plant";
// Above the firmware's 80: the simulated drives stand for hardware, which
// answers a SYNC at once whatever the controller's CPU is doing.
constexpr int kFifoPriority = 90;
constexpr int kPollMs = 2;  // wake on a frame, or every 2 ms for the heartbeats
constexpr double kMinSyncTimeoutMs = 1.0, kMaxSyncTimeoutMs = 10000.0;

struct PlantCliOptions {
  std::string iface, robot, start = "0,0,0.75", json;
  tools::PlantOptionText plant;
  std::string duration = "0";
  std::string sync_timeout_ms = "10";
};

/// Everything a run needs, checked before the bus is opened.
struct PlantSetup {
  RobotParams params;
  std::unique_ptr<host_sim::Plant> plant;  // at rest at --start
  double duration_s = 0.0;
  host_sim::PlantPeerOptions peer;
};

Result<PlantSetup> setup(const PlantCliOptions& o) {
  PlantSetup s;
  ROBOTENIS_ASSIGN_OR_RETURN(s.params, config::load_robot(o.robot));
  ROBOTENIS_ASSIGN_OR_RETURN(const host_sim::PlantOptions plant_options, tools::parse_plant_options(o.plant));
  ROBOTENIS_TRY(tools::check_output_file(o.json, "--json"));
  ROBOTENIS_ASSIGN_OR_RETURN(s.duration_s, config::parse_number(o.duration, "--duration"));
  if (s.duration_s < 0.0) {
    return make_error(Status::kInvalidArgument, "--duration: must be >= 0 (0 runs until a signal), got %s",
                      o.duration.c_str());
  }
  ROBOTENIS_ASSIGN_OR_RETURN(const Vec3 start, config::parse_point(o.start, "--start"));
  Result<std::unique_ptr<host_sim::Plant>> plant = host_sim::make_plant(s.params, plant_options, start);
  if (!plant.ok()) return with_context(plant.error(), "--start");
  s.plant = std::move(*plant);
  ROBOTENIS_ASSIGN_OR_RETURN(
      const double sync_timeout_ms,
      config::parse_in_range(o.sync_timeout_ms, "--sync-timeout-ms", kMinSyncTimeoutMs, kMaxSyncTimeoutMs));
  s.peer.sync_timeout_us = static_cast<std::uint64_t>(sync_timeout_ms * 1000.0);
  ROBOTENIS_TRY(tools::check_interface_name(o.iface));
  return s;
}

/// One socket for drive `axis`, seeing only what a drive receives: NMT, SYNC, its RPDO1 and SDO requests.
Result<std::unique_ptr<can::SocketCanBus>> open_drive_socket(const std::string& iface, std::uint8_t node_id) {
  return can::SocketCanBus::open(iface.c_str(), canopen::drive_receive_filters(node_id));
}

/// Runs the peer until a signal (or the duration): poll the sockets, service the drives.
void serve(host_sim::PlantPeer& peer, std::array<pollfd, kNumArms>& fds, double duration_s) {
  const std::uint64_t t0 = platform::monotonic_now_ns();
  while (!platform::stop_requested()) {
    // A failed poll (EINTR on the stop signal) only means an early look at the sockets.
    (void)::poll(fds.data(), fds.size(), kPollMs);
    const std::uint64_t now_ns = platform::monotonic_now_ns();
    if (duration_s > 0.0 && static_cast<double>(now_ns - t0) * 1e-9 > duration_s) break;
    (void)peer.service(now_ns / 1000U);
  }
}

Result<void> report(const host_sim::PlantPeer& peer, const std::string& json) {
  const host_sim::PlantTruth& t = peer.plant().truth();
  std::printf("%s: %llu control periods simulated; platform at (%.4f, %.4f, %.4f) m; %llu drive inputs refused\n",
              kProg, static_cast<unsigned long long>(peer.periods()), t.p_m.x(), t.p_m.y(), t.p_m.z(),
              static_cast<unsigned long long>(peer.drives().input_refused()));
  int enabled = 0;
  int faulted = 0;
  for (int i = 0; i < kNumArms; ++i) {
    const host_sim::SimulatedCia402Drive& n = peer.drives().node(i);
    enabled += n.enabled() ? 1 : 0;
    faulted += n.power_state() == host_sim::SimPowerState::kFault ? 1 : 0;
    std::printf("  drive %d: NMT %s, power %s\n", i + 1, host_sim::to_string(n.nmt_state()),
                host_sim::to_string(n.power_state()));
  }
  if (json.empty()) return {};
  const nlohmann::ordered_json j{{"periods", peer.periods()},
                                 {"drives_enabled", enabled},
                                 {"drives_faulted", faulted},
                                 {"p_m", {t.p_m.x(), t.p_m.y(), t.p_m.z()}}};
  std::ofstream f(json);
  f << j.dump(2) << "\n";
  if (!f) return make_error(Status::kIoError, "cannot write '%s'", json.c_str());
  return {};
}

Result<int> run(const PlantCliOptions& o) {
  ROBOTENIS_ASSIGN_OR_RETURN(PlantSetup s, setup(o));
  std::array<std::unique_ptr<can::SocketCanBus>, kNumArms> sockets;
  std::array<can::CanBus*, kNumArms> buses{};
  std::array<pollfd, kNumArms> fds{};
  for (std::size_t i = 0; i < kNumArms; ++i) {
    Result<std::unique_ptr<can::SocketCanBus>> socket = open_drive_socket(o.iface, s.params.can.node_ids[i]);
    if (!socket.ok()) {
      tools::print_error(kProg, socket.error());
      return tools::kExitFailure;
    }
    sockets[i] = std::move(*socket);
    buses[i] = sockets[i].get();
    fds[i] = {sockets[i]->fd(), POLLIN, 0};
  }
  ROBOTENIS_ASSIGN_OR_RETURN(const std::unique_ptr<host_sim::PlantPeer> peer,
                             host_sim::PlantPeer::make(s.params, std::move(s.plant), buses, s.peer));

  platform::RealtimeRequest rt;
  rt.fifo_priority = kFifoPriority;
  for (const std::string& w : platform::apply_realtime(rt)) std::fprintf(stderr, "%s: warning: %s\n", kProg, w.c_str());
  platform::install_stop_signals();
  std::fprintf(stderr, "%s: three CiA 402 drives (nodes %u, %u, %u) on %s\n", kProg, s.params.can.node_ids[0],
               s.params.can.node_ids[1], s.params.can.node_ids[2], o.iface.c_str());
  serve(*peer, fds, s.duration_s);
  ROBOTENIS_TRY(report(*peer, o.json));
  return 0;
}

}  // namespace

namespace {

int program(int argc, char** argv) {
  CLI::App app{"robotenis-plant: simulated CiA 402 drives and the robot's plant on a SocketCAN bus"};
  PlantCliOptions o;
  app.add_option("--can", o.iface, "CAN interface (e.g. vcan0)")->required();
  app.add_option("--robot", o.robot, "robot file (reference-robot.toml format)");
  app.add_option("--start", o.start, "where the platform stands at start, X,Y,Z [m] (default 0,0,0.75)");
  tools::add_plant_options(&app, o.plant);
  app.add_option("--duration", o.duration, "exit after this many seconds (default: run until SIGINT/SIGTERM)");
  app.add_option("--json", o.json, "write the final state as JSON");
  app.add_option("--sync-timeout-ms", o.sync_timeout_ms,
                 "a drive without SYNC this long in Operation enabled faults and powers off (default 10)");
  return tools::run_cli(app, argc, argv, kProg, [&] { return run(o); });
}

}  // namespace

int main(int argc, char** argv) {
  return robotenis::tools::guarded_main("robotenis-plant", [&] { return program(argc, argv); });
}
