// robotenis-plant: the bench peer of robotenis-fw. Three simulated CiA 402
// drives (one SocketCAN socket each) and the software plant, on a real CAN
// interface, so the firmware can be flown without a robot.
//
//   robotenis-plant --can IFACE [--robot FILE.toml] [--start X,Y,Z]
//                   [--plant-mass-scale F] [--friction-viscous B] [--friction-coulomb C]
//                   [--encoder-noise N] [--duration S] [--sync-timeout-ms T] [--json FILE]
//                   [--fault-every MIN,MAX [--fault-seed N] [--fault-count N]] [--brakes]
//
// --fault-every MIN,MAX: drive faults injected at random moments (seeded by
// --fault-seed): MIN..MAX s (uniform) after the previous one, at the first
// moment after that when all three drives are in Operation enabled, one drive
// (chosen at random) goes to Fault with an EMCY (a random one of a few CiA 402
// error codes). Each injection is logged on stderr and counted in the JSON
// (faults_injected), so that a soak can check the firmware saw every one.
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
#include <random>
#include <string>
#include <vector>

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
  std::string fault_every;  // "MIN,MAX" [s]; empty: no faults
  std::uint64_t fault_seed = 1;
  std::uint64_t fault_count = 0;  // 0: no limit
  bool brakes = false;
};

/// Random drive faults (--fault-every, --fault-seed).
struct FaultPlan {
  bool on = false;
  double min_s = 0.0, max_s = 0.0;
  std::uint64_t seed = 1;
  std::uint64_t count = 0;  // at most this many (0: no limit)
};

struct Injection {
  double t_s;
  int axis;  // 1..3
  std::uint16_t code;
};

/// Everything a run needs, checked before the bus is opened.
struct PlantSetup {
  RobotParams params;
  std::unique_ptr<host_sim::Plant> plant;  // at rest at --start
  double duration_s = 0.0;
  host_sim::PlantPeerOptions peer;
  FaultPlan faults;
};

Result<FaultPlan> parse_fault_plan(const PlantCliOptions& o) {
  FaultPlan f;
  if (o.fault_every.empty()) return f;
  const std::size_t comma = o.fault_every.find(',');
  if (comma == std::string::npos) {
    return make_error(Status::kInvalidArgument, "--fault-every: expected MIN,MAX in seconds, got '%s'",
                      o.fault_every.c_str());
  }
  constexpr double kMinGapS = 0.1, kMaxGapS = 86400.0;
  ROBOTENIS_ASSIGN_OR_RETURN(
      f.min_s, config::parse_in_range(o.fault_every.substr(0, comma), "--fault-every (MIN)", kMinGapS, kMaxGapS));
  ROBOTENIS_ASSIGN_OR_RETURN(
      f.max_s, config::parse_in_range(o.fault_every.substr(comma + 1), "--fault-every (MAX)", kMinGapS, kMaxGapS));
  if (f.max_s < f.min_s) {
    return make_error(Status::kInvalidArgument, "--fault-every: MAX %g s is below MIN %g s", f.max_s, f.min_s);
  }
  f.on = true;
  f.seed = o.fault_seed;
  f.count = o.fault_count;
  return f;
}

Result<PlantSetup> setup(const PlantCliOptions& o) {
  PlantSetup s;
  ROBOTENIS_ASSIGN_OR_RETURN(s.params, config::load_robot(o.robot));
  ROBOTENIS_ASSIGN_OR_RETURN(host_sim::PlantOptions plant_options, tools::parse_plant_options(o.plant, s.params));
  // --brakes: the robot's holding brakes in its dynamics too, each arm's applied while its own drive is
  // disabled (as the simulated robot of robotenis sim has them), not only the standstill with every drive off.
  plant_options.brakes = o.brakes;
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
  s.peer.brakes = o.brakes;
  ROBOTENIS_ASSIGN_OR_RETURN(s.faults, parse_fault_plan(o));
  ROBOTENIS_TRY(tools::check_interface_name(o.iface));
  return s;
}

/// Injects the drive faults of the plan, at random moments while every drive is enabled.
class FaultInjector {
 public:
  explicit FaultInjector(const FaultPlan& plan) : plan_(plan), rng_(plan.seed) { injections_.reserve(kReserve); }
  void service(host_sim::PlantPeer& peer, double t_s) {
    if (!plan_.on || (plan_.count > 0 && injections_.size() >= plan_.count)) return;
    if (next_s_ < 0.0) next_s_ = t_s + gap();
    if (t_s < next_s_) return;
    for (int i = 0; i < kNumArms; ++i) {
      if (peer.drives().node(i).power_state() != host_sim::SimPowerState::kOperationEnabled) return;
    }
    static constexpr std::array<std::uint16_t, 4> kCodes = {0x2310, 0x3210, 0x4310, 0x7305};  // CiA 402 codes
    const int axis = static_cast<int>(rng_() % kNumArms);
    const std::uint16_t code = kCodes[rng_() % kCodes.size()];
    peer.drives().node(axis).inject_fault(code);
    injections_.push_back({t_s, axis + 1, code});
    std::fprintf(stderr, "robotenis-plant: fault %zu injected at %.3f s: drive %d, EMCY 0x%04X\n", injections_.size(),
                 t_s, axis + 1, code);
    next_s_ = t_s + gap();
  }
  const std::vector<Injection>& injections() const { return injections_; }

 private:
  static constexpr std::size_t kReserve = 4096;
  double gap() {
    return plan_.min_s + (plan_.max_s - plan_.min_s) * std::uniform_real_distribution<double>(0, 1)(rng_);
  }
  FaultPlan plan_;
  std::mt19937_64 rng_;
  double next_s_ = -1.0;
  std::vector<Injection> injections_;
};

/// One socket for drive `axis`, seeing only what a drive receives: NMT, SYNC, its RPDO1 and SDO requests.
Result<std::unique_ptr<can::SocketCanBus>> open_drive_socket(const std::string& iface, std::uint8_t node_id) {
  return can::SocketCanBus::open(iface.c_str(), canopen::drive_receive_filters(node_id));
}

/// Runs the peer until a signal (or the duration): poll the sockets, service the drives.
void serve(host_sim::PlantPeer& peer, std::array<pollfd, kNumArms>& fds, double duration_s, FaultInjector& faults) {
  const std::uint64_t t0 = platform::monotonic_now_ns();
  while (!platform::stop_requested()) {
    // A failed poll (EINTR on the stop signal) only means an early look at the sockets.
    (void)::poll(fds.data(), fds.size(), kPollMs);
    const std::uint64_t now_ns = platform::monotonic_now_ns();
    const double t_s = static_cast<double>(now_ns - t0) * 1e-9;
    if (duration_s > 0.0 && t_s > duration_s) break;
    (void)peer.service(now_ns / 1000U);
    faults.service(peer, t_s);
  }
}

Result<void> report(const host_sim::PlantPeer& peer, const FaultInjector& faults, const std::string& json) {
  const host_sim::PlantTruth& t = peer.plant().truth();
  std::printf("%s: %llu control periods simulated; platform at (%.4f, %.4f, %.4f) m; %llu drive inputs refused\n",
              kProg, static_cast<unsigned long long>(peer.periods()), t.p_m.x(), t.p_m.y(), t.p_m.z(),
              static_cast<unsigned long long>(peer.drives().input_refused()));
  int enabled = 0;
  int faulted = 0;
  std::uint64_t sync_timeouts = 0;  // drives that faulted by themselves (no SYNC in time), not injected
  for (int i = 0; i < kNumArms; ++i) {
    const host_sim::SimulatedCia402Drive& n = peer.drives().node(i);
    enabled += n.enabled() ? 1 : 0;
    faulted += n.power_state() == host_sim::SimPowerState::kFault ? 1 : 0;
    sync_timeouts += n.stats().sync_timeouts;
    std::printf("  drive %d: NMT %s, power %s\n", i + 1, host_sim::to_string(n.nmt_state()),
                host_sim::to_string(n.power_state()));
  }
  if (!faults.injections().empty()) std::printf("  %zu drive faults injected\n", faults.injections().size());
  if (json.empty()) return {};
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const Injection& i : faults.injections()) list.push_back({{"t_s", i.t_s}, {"drive", i.axis}, {"code", i.code}});
  const nlohmann::ordered_json j{{"periods", peer.periods()},
                                 {"drives_enabled", enabled},
                                 {"drives_faulted", faulted},
                                 {"p_m", {t.p_m.x(), t.p_m.y(), t.p_m.z()}},
                                 {"faults_injected", faults.injections().size()},
                                 {"sync_timeouts", sync_timeouts},
                                 {"injections", list}};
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
  FaultInjector faults(s.faults);
  serve(*peer, fds, s.duration_s, faults);
  ROBOTENIS_TRY(report(*peer, faults, o.json));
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
  app.add_option("--fault-every", o.fault_every,
                 "inject a drive fault (EMCY, Fault) MIN..MAX s after the previous one, at random: MIN,MAX");
  app.add_flag("--brakes", o.brakes,
               "holding brakes: each arm's brake is applied while its drive is disabled, and the arms are held "
               "while no drive is enabled (default: free)");
  app.add_option("--fault-count", o.fault_count, "inject at most this many faults (default: no limit)");
  app.add_option("--fault-seed", o.fault_seed, "seed of the fault injection's random moments (default 1)");
  return tools::run_cli(app, argc, argv, kProg, [&] { return run(o); });
}

}  // namespace

int main(int argc, char** argv) {
  return robotenis::tools::guarded_main("robotenis-plant", [&] { return program(argc, argv); });
}
