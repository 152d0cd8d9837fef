// robotenis-fw: the firmware as a Linux real-time process. The same controller
// stack as the simulation (system/controller_stack.hpp); the tick comes from an
// absolute-deadline timer, the drives are CiA 402 nodes on a SocketCAN interface.
//
//   robotenis-fw --can IFACE [--motion FILE] [--vmax V] [--amax A] [--robot FILE.toml]
//                [--control ffpd|ffpd-vel|pd] [--model full|lumped|massless]
//                [--priority N] [--cpu N] [--json FILE] [--fail-above-mm E] [--max-missed-tpdo N]
//
// SIGINT / SIGTERM: controlled stop (references ramp down, drives disabled),
// then NMT stop. Exit status: 0 the motion was flown (or stopped on request),
// 1 a fault stopped the robot or the bus could not be opened, 2 bad input.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "config/motion_file.hpp"
#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "controller/controller.hpp"
#include "drivers/can/socketcan_bus.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "drivers/canopen/codec.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/realtime.hpp"
#include "system/controller_stack.hpp"
#include "tools/cli/cli_common.hpp"
#include "tools/cli/cli_main.hpp"

using namespace robotenis;

namespace {

constexpr const char* kProg = "robotenis-fw";
constexpr int kMaxFifoPriority = 99;
constexpr int kMaxMissedTpdo = 1000;
constexpr double kRunMarginS = 30.0;  // the run gives up this long after the motion's end

struct FwOptions {
  std::string iface, motion, robot, control = "ffpd-vel", model = "full", json;
  std::string vmax = "4", amax = "98.1";
  int priority = 80;
  int cpu = -1;
  double fail_above_mm = 0.0;
  int max_missed = 3;
};

/// Everything a run needs, checked before the bus is opened.
struct FwSetup {
  RobotParams params;
  ControllerConfig controller;
  platform::RealtimeRequest realtime;
};

/// The controller's configuration: law, model and the feedback-loss threshold.
Result<ControllerConfig> controller_config(const FwOptions& o) {
  ControllerConfig cfg;
  ROBOTENIS_ASSIGN_OR_RETURN(cfg.gains.form, config::parse_control(o.control));
  ROBOTENIS_ASSIGN_OR_RETURN(cfg.model, config::parse_model(o.model));
  if (o.max_missed < 1 || o.max_missed > kMaxMissedTpdo) {
    return make_error(Status::kInvalidArgument, "--max-missed-tpdo: must be in 1..1000");
  }
  cfg.supervision.feedback_timeout_ticks = static_cast<std::uint32_t>(o.max_missed);
  return cfg;
}

/// The master's options. The master keeps its own feedback-loss threshold in
/// step with the supervisor's (--max-missed-tpdo).
canopen::MasterOptions master_options() {
  // Feedback loss has one owner, the Supervisor (ControllerConfig::supervision).
  return canopen::MasterOptions{};
}

/// The drive bus on `iface`, reading only the frames the master reads (TPDO1, EMCY, SDO responses, heartbeats).
Result<std::unique_ptr<can::SocketCanBus>> open_drive_bus(const std::string& iface, const RobotParams& params) {
  return can::SocketCanBus::open(iface.c_str(), canopen::master_receive_filters(params.can.node_ids));
}

Result<FwSetup> setup(const FwOptions& o, Motion& motion) {
  FwSetup s;
  ROBOTENIS_ASSIGN_OR_RETURN(s.params, config::load_robot(o.robot));
  ROBOTENIS_TRY(config::load_valid_motion(o.motion, o.vmax, o.amax, DeltaKinematics(s.params), motion));
  ROBOTENIS_ASSIGN_OR_RETURN(s.controller, controller_config(o));
  ROBOTENIS_TRY(tools::check_interface_name(o.iface));
  if (o.priority < 0 || o.priority > kMaxFifoPriority) {
    return make_error(Status::kInvalidArgument, "--priority: must be in 0..99");
  }
  const long cpus = ::sysconf(_SC_NPROCESSORS_CONF);
  if (o.cpu < -1 || o.cpu >= cpus) {
    return make_error(Status::kInvalidArgument, "--cpu: %d is not a CPU of this machine (0..%ld)", o.cpu, cpus - 1);
  }
  if (!std::isfinite(o.fail_above_mm) || o.fail_above_mm < 0.0) {
    return make_error(Status::kInvalidArgument, "--fail-above-mm: must be a finite number >= 0 (0: no bound)");
  }
  ROBOTENIS_TRY(tools::check_output_file(o.json, "--json"));
  s.realtime.fifo_priority = o.priority;
  s.realtime.cpu = o.cpu;
  return s;
}

/// What the run measured.
struct FwReport {
  std::uint64_t ticks = 0;
  double max_error_mm = 0.0;
  double motion_time_s = 0.0;  // how far along the motion the robot got
  double load_sum = 0.0;       // bus load of the operational cycles, for the mean
  std::uint64_t load_n = 0;
  bool signalled = false;
  bool completed = false;
  double mean_load() const { return load_n > 0 ? load_sum / static_cast<double>(load_n) : 0.0; }
};

/// This tick's telemetry record into the report: tracking from the encoders, completion.
void observe(ControllerStack& stack, const DeltaKinematics& kin, FwReport& r) {
  TelemetryRecord record;
  if (!stack.controller().telemetry_buffer().pop(record)) return;  // the telemetry task runs every tick
  const ControllerTelemetry& t = record.telemetry;
  if (t.state == ControllerState::kRunning && t.segment > 0) {
    r.motion_time_s = t.motion_time_s;
    // The tool position from the encoders, as the paper measured it.
    const Result<Vec3> p = kin.forward(t.alpha_rad);
    if (p.ok()) r.max_error_mm = std::max(r.max_error_mm, 1000.0 * (*p - t.desired.p_m).norm());
  }
  if (t.state == ControllerState::kDone) {
    r.completed = true;
    stack.controller().request_stop(StopReason::kFinished);
  }
}

/// The loop: sleep to the deadline, run one tick. Nothing allocates here.
FwReport fly(ControllerStack& stack, const canopen::Cia402Master& master, platform::PeriodicTimer& timer,
             const DeltaKinematics& kin, std::uint64_t limit_ticks) {
  FwReport r;
  while (stack.controller().state() != ControllerState::kStopped && r.ticks < limit_ticks) {
    timer.wait_next();
    if (platform::stop_requested() && !r.signalled) {
      r.signalled = true;
      stack.controller().request_stop(StopReason::kOperatorStop);
    }
    // Task failures are counted in the scheduler's statistics and reported below.
    (void)stack.tick();
    ++r.ticks;
    if (master.operational()) {
      r.load_sum += master.stats().last_cycle_load;
      ++r.load_n;
    }
    observe(stack, kin, r);
  }
  return r;
}

void print_report(const FwReport& r, const ControllerStack& stack, const canopen::Cia402Master& master,
                  const platform::PeriodicTimer& timer) {
  const ControllerTelemetry& t = stack.controller().telemetry();
  const canopen::MasterStats& ms = master.stats();
  const SchedulerStats& ss = stack.scheduler().stats();
  const std::string arm = t.stop_arm != 0 ? ", arm " + std::to_string(t.stop_arm) : "";
  std::printf("%s: %s (stop reason: %s%s)\n", kProg, r.completed ? "motion completed" : "motion not completed",
              to_string(t.stop_reason), arm.c_str());
  std::printf("  ticks %llu, timer overruns %llu (max lateness %.1f us), tick overruns %llu, worst tick %.1f us\n",
              static_cast<unsigned long long>(r.ticks), static_cast<unsigned long long>(timer.overruns()),
              static_cast<double>(timer.max_lateness_ns()) / 1000.0, static_cast<unsigned long long>(ss.overruns),
              static_cast<double>(ss.exec.max_ns) / 1000.0);
  std::printf("  tracking error (encoders + forward kinematics): max %.3f mm\n", r.max_error_mm);
  std::printf(
      "  bus: %llu frames sent, %llu received, load %.1f %% per cycle (max %.1f %%), %llu malformed, %llu missed "
      "TPDOs\n",
      static_cast<unsigned long long>(ms.frames_sent), static_cast<unsigned long long>(ms.frames_received),
      100.0 * r.mean_load(), 100.0 * ms.max_operational_load, static_cast<unsigned long long>(ms.malformed_frames),
      static_cast<unsigned long long>(ms.missed_tpdo));
}

Result<void> write_json(const std::string& path, const FwReport& r, const ControllerStack& stack,
                        const canopen::Cia402Master& master, const platform::PeriodicTimer& timer) {
  if (path.empty()) return {};
  const canopen::MasterStats& ms = master.stats();
  const nlohmann::ordered_json j{{"completed", r.completed},
                                 {"stop_reason", to_string(stack.controller().telemetry().stop_reason)},
                                 {"motion_time_s", r.motion_time_s},
                                 {"max_position_error_mm", r.max_error_mm},
                                 {"ticks", r.ticks},
                                 {"timer_overruns", timer.overruns()},
                                 {"overruns", stack.scheduler().stats().overruns},
                                 {"bus_load_percent", 100.0 * r.mean_load()},
                                 {"bus_load_max_percent", 100.0 * ms.max_operational_load},
                                 {"frames_sent", ms.frames_sent},
                                 {"frames_received", ms.frames_received},
                                 {"malformed_frames", ms.malformed_frames},
                                 {"missed_tpdo", ms.missed_tpdo}};
  std::ofstream f(path);
  f << j.dump(2) << "\n";
  if (!f) return make_error(Status::kIoError, "cannot write '%s'", path.c_str());
  return {};
}

Result<int> run(const FwOptions& o) {
  static Motion motion;  // large fixed-capacity object: keep it off the stack
  ROBOTENIS_ASSIGN_OR_RETURN(const FwSetup s, setup(o, motion));
  Result<std::unique_ptr<can::SocketCanBus>> bus = open_drive_bus(o.iface, s.params);
  if (!bus.ok()) {
    tools::print_error(kProg, bus.error());
    return tools::kExitFailure;
  }
  auto master = std::make_unique<canopen::Cia402Master>(**bus);
  const Result<void> configured = master->configure(s.params, master_options());
  if (!configured.ok()) return with_context(configured.error(), "drive bus");
  static const platform::MonotonicClock clock;
  auto stack = std::make_unique<ControllerStack>();
  const Result<void> assembled = stack->assemble(s.params, s.controller, *master, clock);
  if (!assembled.ok()) return with_context(assembled.error(), "controller");
  const Result<void> loaded = stack->load_motion(motion);
  if (!loaded.ok()) return with_context(loaded.error(), "motion rejected");
  const Result<void> started = stack->start();
  if (!started.ok()) {
    tools::print_error(kProg, started.error());
    return tools::kExitFailure;
  }

  for (const std::string& w : platform::apply_realtime(s.realtime))
    std::fprintf(stderr, "%s: warning: %s\n", kProg, w.c_str());
  platform::install_stop_signals();
  std::fprintf(stderr, "%s: on %s, %d segments, %.3f s; enabling the drives\n", kProg, o.iface.c_str(),
               motion.segment_count(), motion.duration_s());
  platform::PeriodicTimer timer(stack->period_ns());
  const auto limit_ticks = static_cast<std::uint64_t>((motion.duration_s() + kRunMarginS) / s.params.control_period_s);
  const FwReport r = fly(*stack, *master, timer, DeltaKinematics(s.params), limit_ticks);
  // The drives are disabled by the controlled stop already; a refused NMT stop changes nothing for the robot.
  (void)master->shutdown(clock.now_ns() / 1000U);

  print_report(r, *stack, *master, timer);
  ROBOTENIS_TRY(write_json(o.json, r, *stack, *master, timer));
  if (o.fail_above_mm > 0.0 && r.max_error_mm > o.fail_above_mm) {
    std::fprintf(stderr, "%s: error: tracking error %.3f mm above the bound of %.3f mm\n", kProg, r.max_error_mm,
                 o.fail_above_mm);
    return tools::kExitFailure;
  }
  const bool clean =
      r.completed || (r.signalled && stack->controller().telemetry().stop_reason == StopReason::kOperatorStop);
  return clean ? 0 : tools::kExitFailure;
}

}  // namespace

namespace {

int program(int argc, char** argv) {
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
  return tools::run_cli(app, argc, argv, kProg, [&] { return run(o); });
}

}  // namespace

int main(int argc, char** argv) {
  return robotenis::tools::guarded_main("robotenis-fw", [&] { return program(argc, argv); });
}
