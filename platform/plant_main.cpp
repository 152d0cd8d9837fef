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
// the position at the period's end): it runs at the firmware's own rate, and
// stands still, as if braked, while no SYNC comes. Heartbeats go out on time
// regardless. SIGINT/SIGTERM end it (exit 0).
#include <poll.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "cli_main.hpp"
#include "plant_cli.hpp"
#include "drivers/can/socketcan_bus.hpp"
#include "drivers/canopen/codec.hpp"
#include "host_sim/canopen/simulated_drive_bus.hpp"
#include "host_sim/plant.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/realtime.hpp"

using namespace robotenis;

namespace {

struct PlantCliOptions {
  std::string iface, robot, start = "0,0,0.75", json;
  tools::PlantOptionText plant;
  std::string duration = "0";
  std::string sync_timeout_ms = "10";
};

int run(const PlantCliOptions& o) {
  const RobotParams params = tools::load_robot(o.robot);
  host_sim::PlantOptions po;
  tools::parse_plant_options(o.plant, po);
  tools::check_output_file(o.json, "--json");
  const double duration_s = tools::parse_number(o.duration, "--duration");
  if (duration_s < 0.0) throw tools::CliError("--duration: must be >= 0 (0 runs until a signal), got " + o.duration);
  auto plant = std::make_unique<host_sim::Plant>();
  const Error pe = plant->configure(params, po);
  if (pe.code != Status::kOk) throw tools::CliError("plant: " + tools::describe(pe));
  const Error re = plant->reset(tools::parse_point(o.start, "--start"));
  if (re.code != Status::kOk) throw tools::CliError("--start: " + tools::describe(re));

  const double sync_timeout_ms = tools::parse_in_range(o.sync_timeout_ms, "--sync-timeout-ms", 1.0, 10000.0);
  if (o.iface.empty() || o.iface.size() > 15) {
    throw tools::CliError("--can: '" + o.iface + "' is not an interface name (1 to 15 characters)");
  }

  // One socket per drive, each seeing only what a drive receives: NMT, SYNC, its RPDO1 and SDO requests.
  std::array<std::unique_ptr<can::SocketCanBus>, kNumArms> sockets;
  std::array<can::CanBus*, kNumArms> buses{};
  std::array<pollfd, kNumArms> fds{};
  for (std::size_t i = 0; i < kNumArms; ++i) {
    auto opened = can::SocketCanBus::open(o.iface.c_str(), canopen::drive_receive_filters(params.can.node_ids[i]));
    if (!opened.ok()) {
      std::fprintf(stderr, "robotenis-plant: error: %s\n", opened.error().context.data());
      return 1;
    }
    sockets[i] = std::move(opened.value());
    buses[i] = sockets[i].get();
    fds[i] = {sockets[i]->fd(), POLLIN, 0};
  }
  auto drives = std::make_unique<host_sim::SimulatedDriveBus>(
      buses, *plant, params, 100000, static_cast<std::uint64_t>(sync_timeout_ms * 1000.0));

  // Above the firmware's 80: the simulated drives stand for hardware, which
  // answers a SYNC at once whatever the controller's CPU is doing.
  platform::RealtimeRequest rt;
  rt.fifo_priority = 90;
  for (const std::string& w : platform::apply_realtime(rt)) std::fprintf(stderr, "robotenis-plant: warning: %s\n", w.c_str());
  platform::install_stop_signals();
  std::fprintf(stderr, "robotenis-plant: three CiA 402 drives (nodes %u, %u, %u) on %s\n", params.can.node_ids[0],
               params.can.node_ids[1], params.can.node_ids[2], o.iface.c_str());

  const std::uint64_t t0 = platform::monotonic_now_ns();
  std::uint64_t periods = 0;
  std::uint64_t syncs_seen = drives->syncs();
  while (!platform::stop_requested()) {
    (void)::poll(fds.data(), fds.size(), 2);  // wake on a frame, or every 2 ms for the heartbeats
    const std::uint64_t now_ns = platform::monotonic_now_ns();
    if (duration_s > 0.0 && static_cast<double>(now_ns - t0) * 1e-9 > duration_s) break;
    drives->process_frames(now_ns / 1000U);
    const std::uint64_t syncs = drives->syncs();
    if (syncs != syncs_seen) {
      // One period per SYNC (a burst of SYNCs after a stall would be integrated one by one).
      for (; syncs_seen < syncs; ++syncs_seen) {
        plant->tick();
        ++periods;
      }
      drives->publish_feedback();
    }
  }
  const host_sim::PlantTruth& t = plant->truth();
  std::printf("robotenis-plant: %llu control periods simulated; platform at (%.4f, %.4f, %.4f) m; %llu drive inputs refused\n",
              static_cast<unsigned long long>(periods), t.p_m.x(), t.p_m.y(), t.p_m.z(),
              static_cast<unsigned long long>(drives->input_refused()));
  int enabled = 0;
  int faulted = 0;
  for (int i = 0; i < kNumArms; ++i) {
    const host_sim::SimulatedCia402Drive& n = drives->node(i);
    enabled += n.enabled() ? 1 : 0;
    faulted += n.power_state() == host_sim::SimPowerState::kFault ? 1 : 0;
    std::printf("  drive %d: NMT %s, power %s\n", i + 1, host_sim::to_string(n.nmt_state()), host_sim::to_string(n.power_state()));
  }
  if (!o.json.empty()) {
    std::ofstream f(o.json);
    f << "{\"periods\": " << periods << ", \"drives_enabled\": " << enabled << ", \"drives_faulted\": " << faulted
      << ", \"p_m\": [" << t.p_m.x() << ", "
      << t.p_m.y() << ", " << t.p_m.z() << "]}\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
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
  return tools::run_cli(app, argc, argv, "robotenis-plant", [&] { return run(o); });
}
