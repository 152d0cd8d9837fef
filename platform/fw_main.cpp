// robotenis-fw: the firmware as a Linux real-time process. The same Controller
// and Scheduler as the simulation; the tick comes from an absolute-deadline
// timer, the drives are CiA 402 nodes on a SocketCAN interface.
//
//   robotenis-fw --can IFACE [--motion FILE] [--vmax V] [--amax A] [--robot FILE.toml]
//                [--control ffpd|ffpd-vel|pd] [--model full|lumped|massless]
//                [--priority N] [--cpu N] [--json FILE] [--fail-above-mm E] [--max-missed-tpdo N]
//
// SIGINT / SIGTERM: controlled stop (references ramp down, drives disabled),
// then NMT stop. Exit status: 0 the motion was flown (or stopped on request),
// 1 a fault stopped the robot or the bus could not be opened, 2 bad input.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "cli_main.hpp"
#include "controller/controller.hpp"
#include "drivers/can/socketcan_bus.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "motion_file.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/realtime.hpp"
#include "scheduler/scheduler.hpp"

using namespace robotenis;

namespace {

struct FwOptions {
  std::string iface, motion, robot, control = "ffpd-vel", model = "full", json;
  std::string vmax = "4", amax = "98.1";
  int priority = 80;
  int cpu = -1;
  double fail_above_mm = 0.0;
  int max_missed = 3;
};

int run(const FwOptions& o) {
  const RobotParams params = tools::load_robot(o.robot);
  const DeltaKinematics kin(params);
  std::vector<Vec3> waypoints;
  std::string error;
  if (o.motion.empty() ? !tools::parse_motion_text(tools::builtin_tabletennis_motion_text(), "built-in", waypoints, error)
                       : !tools::load_motion_file(o.motion, waypoints, error)) {
    throw tools::CliError(error);
  }
  static Motion motion;
  tools::build_valid_motion(waypoints, tools::parse_positive(o.vmax, "--vmax"), tools::parse_positive(o.amax, "--amax"),
                            kin, motion);
  ControllerConfig cfg;
  if (parse_control_form(o.control.c_str(), cfg.gains.form) != Status::kOk) {
    throw tools::CliError("--control: '" + o.control + "' is not one of ffpd, ffpd-vel, pd-vel, pd");
  }
  cfg.model = tools::parse_model(o.model);

  if (o.max_missed < 1 || o.max_missed > 1000) throw tools::CliError("--max-missed-tpdo: must be in 1..1000");
  if (o.iface.empty() || o.iface.size() > 15) {
    throw tools::CliError("--can: '" + o.iface + "' is not an interface name (1 to 15 characters)");
  }
  if (o.priority < 0 || o.priority > 99) throw tools::CliError("--priority: must be in 0..99");
  const long cpus = ::sysconf(_SC_NPROCESSORS_CONF);
  if (o.cpu < -1 || o.cpu >= cpus) {
    throw tools::CliError("--cpu: " + std::to_string(o.cpu) + " is not a CPU of this machine (0.." + std::to_string(cpus - 1) + ")");
  }
  if (!std::isfinite(o.fail_above_mm) || o.fail_above_mm < 0.0) {
    throw tools::CliError("--fail-above-mm: must be a finite number >= 0 (0: no bound)");
  }
  tools::check_output_file(o.json, "--json");

  // The bus: only the frames the master reads (TPDO1, EMCY, SDO responses, heartbeats).
  auto opened = can::SocketCanBus::open(o.iface.c_str(), canopen::master_receive_filters(params.can.node_ids));
  if (!opened.ok()) {
    std::fprintf(stderr, "robotenis-fw: error: %s\n", opened.error().context.data());
    return 1;
  }
  std::unique_ptr<can::SocketCanBus> bus = std::move(opened.value());
  canopen::MasterOptions mo;
  cfg.supervision.feedback_timeout_ticks = static_cast<std::uint32_t>(o.max_missed);
  auto master = std::make_unique<canopen::Cia402Master>(*bus);
  const Error me = master->configure(params, mo);
  if (me.code != Status::kOk) throw tools::CliError("drive bus: " + tools::describe(me));
  auto controller = std::make_unique<Controller>();
  const Error ce = controller->configure(params, cfg, *master);
  if (ce.code != Status::kOk) throw tools::CliError("controller: " + tools::describe(ce));
  const Error le = controller->load_motion(motion);
  if (le.code != Status::kOk) throw tools::CliError("motion rejected: " + tools::describe(le));

  platform::MonotonicClock clock;
  SchedulerConfig sc;
  sc.period_ns = static_cast<std::uint64_t>(std::llround(params.control_period_s * 1e9));
  auto scheduler = std::make_unique<Scheduler>(clock, sc);
  if (controller->add_tasks(*scheduler) != Status::kOk || scheduler->start() != Status::kOk ||
      controller->start() != Status::kOk) {
    std::fprintf(stderr, "robotenis-fw: error: the controller did not start\n");
    return 1;
  }

  platform::RealtimeRequest rt;
  rt.fifo_priority = o.priority;
  rt.cpu = o.cpu;
  for (const std::string& w : platform::apply_realtime(rt)) std::fprintf(stderr, "robotenis-fw: warning: %s\n", w.c_str());
  platform::install_stop_signals();
  std::fprintf(stderr, "robotenis-fw: on %s, %d segments, %.3f s; enabling the drives\n", o.iface.c_str(),
               motion.segment_count(), motion.duration_s());

  // The loop: sleep to the deadline, run one tick. Nothing allocates here.
  platform::PeriodicTimer timer(sc.period_ns);
  double max_error_mm = 0.0;
  double motion_time_s = 0.0;  // how far along the motion the robot got
  double load_sum = 0.0;  // bus load of the operational cycles, for the mean
  std::uint64_t load_n = 0;
  bool signalled = false;
  bool completed = false;
  std::uint64_t ticks = 0;
  const auto limit_ticks = static_cast<std::uint64_t>((motion.duration_s() + 30.0) / params.control_period_s);
  while (controller->state() != ControllerState::kStopped && ticks < limit_ticks) {
    timer.wait_next();
    if (platform::stop_requested() && !signalled) {
      signalled = true;
      controller->request_stop(StopReason::kOperatorStop);
    }
    (void)scheduler->tick();
    ++ticks;
    if (master->operational()) {
      load_sum += master->stats().last_cycle_load;
      ++load_n;
    }
    TelemetryRecord record;
    if (!controller->telemetry_buffer().pop(record)) continue;  // the telemetry task runs every tick
    const ControllerTelemetry& t = record.telemetry;
    if (t.state == ControllerState::kRunning && t.segment > 0) {
      motion_time_s = t.motion_time_s;
      // The tool position from the encoders, as the paper measured it.
      const Result<Vec3> p = kin.forward(t.alpha_rad);
      if (p.ok()) max_error_mm = std::max(max_error_mm, 1000.0 * (*p - t.desired.p_m).norm());
    }
    if (t.state == ControllerState::kDone) {
      completed = true;
      controller->request_stop(StopReason::kFinished);
    }
  }
  (void)master->shutdown(clock.now_ns() / 1000U);

  const ControllerTelemetry& t = controller->telemetry();
  const canopen::MasterStats& ms = master->stats();
  const SchedulerStats& ss = scheduler->stats();
  const double mean_load = load_n > 0 ? load_sum / static_cast<double>(load_n) : 0.0;
  const bool clean = completed || (signalled && t.stop_reason == StopReason::kOperatorStop);
  std::printf("robotenis-fw: %s (stop reason: %s%s)\n", completed ? "motion completed" : "motion not completed",
              to_string(t.stop_reason), t.stop_arm ? (", arm " + std::to_string(t.stop_arm)).c_str() : "");
  std::printf("  ticks %llu, timer overruns %llu (max lateness %.1f us), tick overruns %llu, worst tick %.1f us\n",
              static_cast<unsigned long long>(ticks), static_cast<unsigned long long>(timer.overruns()),
              static_cast<double>(timer.max_lateness_ns()) / 1000.0, static_cast<unsigned long long>(ss.overruns),
              static_cast<double>(ss.exec.max_ns) / 1000.0);
  std::printf("  tracking error (encoders + forward kinematics): max %.3f mm\n", max_error_mm);
  std::printf("  bus: %llu frames sent, %llu received, load %.1f %% per cycle (max %.1f %%), %llu malformed, %llu missed TPDOs\n",
              static_cast<unsigned long long>(ms.frames_sent), static_cast<unsigned long long>(ms.frames_received),
              100.0 * mean_load, 100.0 * ms.max_operational_load,
              static_cast<unsigned long long>(ms.malformed_frames), static_cast<unsigned long long>(ms.missed_tpdo));
  if (!o.json.empty()) {
    std::ofstream f(o.json);
    f << "{\"completed\": " << (completed ? "true" : "false") << ", \"stop_reason\": \"" << to_string(t.stop_reason)
      << "\", \"motion_time_s\": " << motion_time_s << ", \"max_position_error_mm\": " << max_error_mm
      << ", \"ticks\": " << ticks
      << ", \"timer_overruns\": " << timer.overruns() << ", \"overruns\": " << ss.overruns
      << ", \"bus_load_percent\": " << 100.0 * mean_load << ", \"bus_load_max_percent\": " << 100.0 * ms.max_operational_load
      << ", \"frames_sent\": " << ms.frames_sent
      << ", \"frames_received\": " << ms.frames_received << ", \"malformed_frames\": " << ms.malformed_frames
      << ", \"missed_tpdo\": " << ms.missed_tpdo << "}\n";
  }
  if (o.fail_above_mm > 0.0 && max_error_mm > o.fail_above_mm) {
    std::fprintf(stderr, "robotenis-fw: error: tracking error %.3f mm above the bound of %.3f mm\n", max_error_mm,
                 o.fail_above_mm);
    return 1;
  }
  return clean ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"robotenis-fw: the RoboTenis controller as a real-time Linux process on a SocketCAN bus"};
  FwOptions o;
  app.add_option("--can", o.iface, "CAN interface (e.g. can0, vcan0)")->required();
  app.add_option("--motion", o.motion, "motion file (default: the built-in table-tennis motion)");
  app.add_option("--vmax", o.vmax, "peak speed of every segment [m/s] (default 4)");
  app.add_option("--amax", o.amax, "peak acceleration of every segment [m/s^2] (default 98.1)");
  app.add_option("--robot", o.robot, "robot file (reference-robot.toml format)");
  app.add_option("--control", o.control, "control law: ffpd, ffpd-vel (default), pd-vel, pd");
  app.add_option("--model", o.model, "feed-forward model: full (default), lumped, massless");
  app.add_option("--priority", o.priority, "SCHED_FIFO priority, 0 for none (default 80)");
  app.add_option("--cpu", o.cpu, "pin to this CPU (default: no pinning)");
  app.add_option("--json", o.json, "write the run's figures as JSON");
  app.add_option("--fail-above-mm", o.fail_above_mm, "exit 1 if the tracking error exceeds this [mm] (for tests)");
  app.add_option("--max-missed-tpdo", o.max_missed,
                 "consecutive cycles without a drive's feedback before the robot stops (default 3)");
  return tools::run_cli(app, argc, argv, "robotenis-fw", [&] { return run(o); });
}
