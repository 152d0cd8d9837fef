// robotenis-fw: the firmware as a Linux real-time process. The same controller
// stack as the simulation (system/controller_stack.hpp); the tick comes from an
// absolute-deadline timer, the drives are CiA 402 nodes on a SocketCAN interface.
//
//   robotenis-fw --can IFACE [--motion FILE] [--vmax V] [--amax A] [--robot FILE.toml] [--drive-setup FILE.toml]
//                [--control ffpd|ffpd-vel|pd] [--model full|lumped|massless]
//                [--priority N] [--cpu N] [--json FILE] [--log FILE] [--fail-above-mm E] [--max-missed-tpdo N]
//                [--heartbeat-timeout-ms MS]
//                [--udp-port P] [--udp-address A] [--repeat-for S] [--approach-speed V] [--exit-on-fault]
//                [--targets-udp ADDR:PORT [--ready X,Y,Z] [--play [--scene FILE]]]
//
// With --targets-udp the robot flies no motion file: it approaches the ready
// point (default 0,0,0.75), holds there and takes targets over UDP
// (tools/fw/target_link.hpp, docs/target-protocol.md) until it is stopped
// (signal, STOP). With --play as well it plays table tennis: the port takes the
// vision computer's camera detections instead, and the firmware's player (ball
// estimator and hit planner, as in `robotenis play`) sends the targets
// (tools/fw/board_player.hpp).
//
// The motion is flown once; the process then ends (status 0). With
// --repeat-for S it is flown again and again, back to back, for S seconds.
// A fault stops the robot in a controlled way; the process then waits, drives
// disabled, for the operator: RESET (UDP, see tools/fw/operator_link.hpp, or
// SIGUSR1) resets the drives' faults, enables them holding where the robot
// stands and flies the motion again at once, from an approach to its start.
// A reset that is refused (not stopped, a drive still faulted) is answered with
// the reason and changes nothing. --exit-on-fault ends the process at a fault
// stop instead (status 3).
//
// SIGINT / SIGTERM: controlled stop (references ramp down, drives disabled),
// then NMT stop, and exit. Exit status (tools/cli/cli_main.hpp): 0 the motion
// was flown, or the run was stopped on request (signal, STOP) with no fault left
// standing; 1 the bus could not be opened, or --fail-above-mm; 2 bad input;
// 3 the run ended in a fault stop that was not recovered; 4 a drive was still
// enabled at the end.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "config/drive_setup_file.hpp"
#include "config/motion_file.hpp"
#include "config/motion_request.hpp"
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
#include "tools/cli/scene_file.hpp"
#include "tools/fw/board_checks.hpp"
#include "tools/fw/board_player.hpp"
#include "tools/fw/operator_link.hpp"
#include "tools/fw/run_log.hpp"
#include "tools/fw/target_link.hpp"

using namespace robotenis;

namespace {

constexpr const char* kProg = "robotenis-fw";
constexpr int kMaxFifoPriority = 99;
constexpr int kMaxMissedTpdo = 1000;
constexpr double kMaxHeartbeatTimeoutMs = 1000.0;
constexpr double kRunMarginS = 30.0;  // a single flight gives up this long after the motion's end
constexpr double kMaxRepeatS = 7.0 * 24.0 * 3600.0;
constexpr std::size_t kStopReasons = kStopReasonCount;
constexpr std::size_t kFaultKinds = static_cast<std::size_t>(DriveFault::kConfiguration) + 1;

struct FwOptions {
  std::string iface, robot, control = "ffpd-vel", model = "full", json;
  std::string log;               // --log: every tick's telemetry as CSV (tools/fw/run_log.hpp), for robotenis identify
  std::string drive_setup;       // --drive-setup: the drives' own SDO writes ("" = none)
  config::MotionRequest motion;  // --motion, --vmax, --amax, --pass-through, --torque-margin, --time-scale
  int priority = 80;
  int cpu = -1;
  double fail_above_mm = 0.0;
  int max_missed = 3;
  std::string heartbeat_timeout_ms;  // "" = the master's default, 3 producer periods
  int udp_port = -1;                 // -1: no UDP link
  std::string udp_address = "127.0.0.1";
  std::string repeat_for = "0";
  std::string approach_speed = "0.05";
  bool exit_on_fault = false;
  std::string targets_udp;  // empty: fly the motion
  std::string ready = "0,0,0.75";
  bool play = false;  // --play: detections on the targets' port, the player sends the targets
  std::string scene;  // --scene: the table-tennis scene ("" = SPEC 10's)
};

/// Everything a run needs, checked before the bus is opened.
struct FwSetup {
  RobotParams params;
  ControllerConfig controller;
  platform::RealtimeRequest realtime;
  canopen::MasterOptions master;  // the drive set-up file's writes in it
  double repeat_for_s = 0.0;
  bool targets = false;  // --targets-udp: the target mode
  tools::UdpEndpoint targets_at;
  Vec3 ready_m = Vec3::Zero();
  bool play = false;
  game::GameScene scene{};
};

/// --targets-udp ADDR:PORT and --ready X,Y,Z.
Result<void> check_target_options(const FwOptions& o, FwSetup& s) {
  if (!o.play && !o.scene.empty()) return make_error(Status::kInvalidArgument, "--scene is for --play");
  if (o.targets_udp.empty()) {
    if (o.play)
      return make_error(Status::kInvalidArgument, "--play needs --targets-udp ADDR:PORT (the detections' port)");
    return {};
  }
  s.targets = true;
  if (o.play) {
    s.play = true;
    ROBOTENIS_ASSIGN_OR_RETURN(const tools::SceneSetup scene, tools::load_scene(o.scene));
    s.scene = scene.scene;
  }
  ROBOTENIS_ASSIGN_OR_RETURN(s.targets_at, tools::parse_udp_endpoint(o.targets_udp, "--targets-udp"));
  std::string rest = o.ready;
  static const char* const names[3] = {"--ready X", "--ready Y", "--ready Z"};
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = rest.find(',');
    if ((k < 2) == (comma == std::string::npos)) {
      return make_error(Status::kInvalidArgument, "--ready: '%s' is not X,Y,Z (three numbers in m)", o.ready.c_str());
    }
    ROBOTENIS_ASSIGN_OR_RETURN(s.ready_m[k], config::parse_number(rest.substr(0, comma), names[k]));
    rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
  }
  return {};
}

/// The controller's configuration: law, model, the robot file's gains and the feedback-loss threshold.
Result<ControllerConfig> controller_config(const FwOptions& o, const RobotParams& params) {
  ControllerConfig cfg = controller_config_for(params);
  ROBOTENIS_ASSIGN_OR_RETURN(cfg.gains.form, config::parse_control(o.control));
  ROBOTENIS_ASSIGN_OR_RETURN(cfg.model, config::parse_model(o.model));
  ROBOTENIS_ASSIGN_OR_RETURN(cfg.torque_margin, config::parse_torque_margin(o.motion));
  if (o.max_missed < 1 || o.max_missed > kMaxMissedTpdo) {
    return make_error(Status::kInvalidArgument, "--max-missed-tpdo: must be in 1..1000");
  }
  cfg.supervision.feedback_timeout_ticks = static_cast<std::uint32_t>(o.max_missed);
  constexpr double kMinApproach = 0.01, kMaxApproach = 0.5;  // [m/s]
  ROBOTENIS_ASSIGN_OR_RETURN(cfg.approach_speed_m_s,
                             config::parse_in_range(o.approach_speed, "--approach-speed", kMinApproach, kMaxApproach));
  return cfg;
}

/// The master's options: its defaults (feedback loss has one owner, the
/// Supervisor: ControllerConfig::supervision, --max-missed-tpdo), and the
/// drives' own set-up writes from --drive-setup.
Result<canopen::MasterOptions> master_options(const FwOptions& o) {
  canopen::MasterOptions m;
  if (!o.heartbeat_timeout_ms.empty()) {
    // Above the producer time, which the master checks again when it configures.
    const double producer_ms = canopen::kDefaultHeartbeatProducer_ms;
    ROBOTENIS_ASSIGN_OR_RETURN(const double ms, config::parse_in_range(o.heartbeat_timeout_ms, "--heartbeat-timeout-ms",
                                                                       producer_ms, kMaxHeartbeatTimeoutMs));
    if (ms <= producer_ms) {
      return make_error(Status::kInvalidArgument, "--heartbeat-timeout-ms: %s must exceed the %g ms heartbeat period",
                        o.heartbeat_timeout_ms.c_str(), producer_ms);
    }
    m.heartbeat_timeout_us = static_cast<std::uint64_t>(ms * 1000.0);
  }
  if (!o.drive_setup.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(m.setup, config::load_drive_setup_file(o.drive_setup));
  }
  return m;
}

/// The drive bus on `iface`, reading only the frames the master reads (TPDO1, EMCY, SDO responses, heartbeats).
Result<std::unique_ptr<can::SocketCanBus>> open_drive_bus(const std::string& iface, const RobotParams& params) {
  return can::SocketCanBus::open(iface.c_str(), canopen::master_receive_filters(params.can.node_ids));
}

Result<void> check_operator_options(const FwOptions& o, FwSetup& s) {
  if (o.udp_port < -1 || o.udp_port > 65535) {
    return make_error(Status::kInvalidArgument, "--udp-port: %d is not a UDP port (0..65535)", o.udp_port);
  }
  ROBOTENIS_ASSIGN_OR_RETURN(s.repeat_for_s, config::parse_in_range(o.repeat_for, "--repeat-for", 0.0, kMaxRepeatS));
  return {};
}

Result<FwSetup> setup(const FwOptions& o, config::MotionStore& motion) {
  FwSetup s;
  ROBOTENIS_ASSIGN_OR_RETURN(s.params, config::load_robot(o.robot));
  ROBOTENIS_ASSIGN_OR_RETURN(s.master, master_options(o));
  ROBOTENIS_TRY(config::build_motion(o.motion, s.params, motion));
  const std::string scaled = config::describe_scaling(motion);
  if (!scaled.empty()) std::fprintf(stderr, "%s: %s\n", kProg, scaled.c_str());
  ROBOTENIS_ASSIGN_OR_RETURN(s.controller, controller_config(o, s.params));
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
  ROBOTENIS_TRY(check_operator_options(o, s));
  ROBOTENIS_TRY(check_target_options(o, s));
  ROBOTENIS_TRY(tools::check_output_file(o.json, "--json"));
  ROBOTENIS_TRY(tools::check_output_file(o.log, "--log"));
  s.realtime.fifo_priority = o.priority;
  s.realtime.cpu = o.cpu;
  return s;
}

bool is_fault_stop(StopReason r) {
  return r != StopReason::kNone && r != StopReason::kOperatorStop && r != StopReason::kFinished;
}

/// Durations of the recovery, in ticks: the last and the largest.
struct Span {
  std::uint64_t last = 0, max = 0, n = 0;
  void add(std::uint64_t ticks) {
    last = ticks;
    max = std::max(max, ticks);
    ++n;
  }
};

/// What the run measured.
struct FwReport {
  std::uint64_t ticks = 0;
  double max_error_mm = 0.0;
  double motion_time_s = 0.0;  // how far along the motion the robot got (the last flight)
  double load_sum = 0.0;       // bus load of the operational cycles, for the mean
  std::uint64_t load_n = 0;
  bool signalled = false;
  bool operator_stop = false;  // STOP over UDP
  bool completed = false;      // the last flight reached the motion's end
  std::uint64_t motions_started = 0, motions_completed = 0, motions_stopped = 0;
  std::array<std::uint64_t, kStopReasons> stops{};       // by reason
  std::uint64_t fault_events = 0;                        // a fault appeared (rising edge of "any drive faulted")
  std::array<std::uint64_t, kFaultKinds> axis_faults{};  // rising edges per drive, summed, by DriveFault
  std::uint64_t resets_accepted = 0, resets_refused = 0, resets_recovered = 0, resets_failed = 0;
  std::uint64_t reset_signals = 0;  // SIGUSR1
  Span fault_to_stopped, reset_to_ready, fault_to_ready;
  double mean_load() const { return load_n > 0 ? load_sum / static_cast<double>(load_n) : 0.0; }
};

/// The loop's memory of the last tick, for the edges it counts.
struct Watch {
  SequencerMode mode = SequencerMode::kIdle;
  ResetState reset = ResetState::kNone;
  bool any_fault = false;
  std::array<DriveFault, kNumArms> fault{};
  bool in_flight = false;          // a motion started and neither completed nor stopped yet
  std::uint64_t fault_tick = 0;    // tick of the last fault's appearance (0: none pending)
  std::uint64_t reset_tick = 0;    // tick the last accepted reset was asked (0: none pending)
  bool operator_reset = false;     // that reset came from the operator (not a re-flight)
  std::uint64_t flight_start = 0;  // tick of the start, or of the last accepted reset
};

/// The fault, stop and reset edges of this tick, counted in the report and told on stderr.
void count_edges(const Controller& c, std::uint64_t tick, Watch& w, FwReport& r) {
  const TickSignals& pins = c.signals();
  bool any_fault = false;
  for (std::size_t i = 0; i < kNumArms; ++i) {
    const DriveFault f = pins.feedback.axis[i].fault;
    any_fault = any_fault || f != DriveFault::kNone;
    if (f != DriveFault::kNone && w.fault[i] == DriveFault::kNone && !pins.fault_reset) {
      ++r.axis_faults[static_cast<std::size_t>(f)];
    }
    w.fault[i] = f;
  }
  if (any_fault && !w.any_fault && !pins.fault_reset) {
    ++r.fault_events;
    w.fault_tick = tick;
  }
  w.any_fault = any_fault;
  const SequencerMode m = c.mode();
  if (m == SequencerMode::kMotion && w.mode != SequencerMode::kMotion) {
    ++r.motions_started;
    w.in_flight = true;
    r.completed = false;
  }
  if (m == SequencerMode::kDone && w.mode != SequencerMode::kDone) {
    ++r.motions_completed;
    w.in_flight = false;
    r.completed = true;
  }
  if (m == SequencerMode::kStopped && w.mode != SequencerMode::kStopped) {
    const StopReason why = c.telemetry().stop_reason;
    ++r.stops[static_cast<std::size_t>(why)];
    if (w.in_flight) ++r.motions_stopped;
    w.in_flight = false;
    if (is_fault_stop(why) && w.fault_tick != 0) r.fault_to_stopped.add(tick - w.fault_tick);
    if (is_fault_stop(why)) {
      std::fprintf(stderr, "%s: stopped at tick %llu: %s (arm %d); waiting for RESET\n", kProg,
                   static_cast<unsigned long long>(tick), to_string(why), c.telemetry().stop_arm);
    }
  }
  // Ready again: every drive enabled after a reset (the enabling done).
  if (w.mode == SequencerMode::kEnabling && m != SequencerMode::kEnabling && m != SequencerMode::kStopping &&
      w.reset_tick != 0) {
    if (w.operator_reset) {
      r.reset_to_ready.add(tick - w.reset_tick);
      if (w.fault_tick != 0) r.fault_to_ready.add(tick - w.fault_tick);
      std::fprintf(stderr, "%s: ready again at tick %llu, %.1f ms after the reset\n", kProg,
                   static_cast<unsigned long long>(tick), static_cast<double>(tick - w.reset_tick));
    }
    w.reset_tick = 0;
    w.fault_tick = 0;
  }
  const ResetState rs = c.reset_report().state;
  if (rs != w.reset && w.operator_reset) {
    if (rs == ResetState::kRecovered) ++r.resets_recovered;
    if (rs == ResetState::kFailed) {
      ++r.resets_failed;
      std::fprintf(stderr, "%s: reset failed: drive %d still reports %s\n", kProg, c.reset_report().arm,
                   to_string(c.reset_report().fault));
    }
  }
  w.reset = rs;
  w.mode = m;
}

/// This tick's telemetry record into the report: tracking from the encoders.
void observe(ControllerStack& stack, const DeltaKinematics& kin, tools::RunLog* log, FwReport& r) {
  TelemetryRecord record;
  if (!stack.controller().telemetry_buffer().pop(record)) return;  // the telemetry task runs every tick
  const ControllerTelemetry& t = record.telemetry;
  if (log != nullptr) log->push(t);  // a copy into its queue: the disk is its writer thread's
  if (t.state == ControllerState::kRunning && t.segment > 0) {
    r.motion_time_s = t.motion_time_s;
    // The tool position from the encoders, as the paper measured it.
    const Result<Vec3> p = kin.forward(t.alpha_rad);
    if (p.ok()) r.max_error_mm = std::max(r.max_error_mm, 1000.0 * (*p - t.desired.p_m).norm());
  }
}

/// A reset asked by the operator (or the re-flight of --repeat-for); the answer into `out`.
void do_reset(Controller& c, std::uint64_t tick, bool by_operator, Watch& w, FwReport& r, char* out, std::size_t n) {
  const Result<void> res = c.reset();
  if (!res.ok()) {
    if (by_operator) ++r.resets_refused;
    (void)std::snprintf(out, n, "ERR %s", res.error().context.data());
    return;
  }
  if (by_operator) ++r.resets_accepted;
  w.reset_tick = tick;
  w.flight_start = tick;
  w.operator_reset = by_operator;
  (void)std::snprintf(out, n, "OK reset: resetting the drives' faults, then the motion again from the approach");
}

void status_text(const Controller& c, const FwReport& r, char* out, std::size_t n) {
  const ControllerTelemetry& t = c.telemetry();
  (void)std::snprintf(
      out, n,
      "OK mode=%s stop_reason=%s arm=%d reset=%s motions=%llu completed=%llu stopped=%llu faults=%llu "
      "resets=%llu refused=%llu",
      to_string(c.mode()), to_string(t.stop_reason), t.stop_arm, to_string(c.reset_report().state),
      static_cast<unsigned long long>(r.motions_started), static_cast<unsigned long long>(r.motions_completed),
      static_cast<unsigned long long>(r.motions_stopped), static_cast<unsigned long long>(r.fault_events),
      static_cast<unsigned long long>(r.resets_accepted), static_cast<unsigned long long>(r.resets_refused));
}

/// The operator's commands of this tick: SIGUSR1, then the UDP mailbox (one a tick).
void serve_operator(Controller& c, tools::OperatorLink* link, std::uint64_t tick, Watch& w, FwReport& r) {
  char answer[tools::kMaxAnswerBytes];
  if (tools::take_reset_signal()) {
    ++r.reset_signals;
    do_reset(c, tick, true, w, r, answer, sizeof answer);
    std::fprintf(stderr, "%s: SIGUSR1: %s\n", kProg, answer);
  }
  tools::OperatorCommand cmd = tools::OperatorCommand::kNone;
  if (link == nullptr || !link->take(cmd)) return;
  switch (cmd) {
    case tools::OperatorCommand::kReset: do_reset(c, tick, true, w, r, answer, sizeof answer); break;
    case tools::OperatorCommand::kStop:
      r.operator_stop = true;
      c.request_stop(StopReason::kOperatorStop);
      (void)std::snprintf(answer, sizeof answer, "OK stop: mode %s", to_string(c.mode()));
      break;
    case tools::OperatorCommand::kStatus:
    case tools::OperatorCommand::kNone: status_text(c, r, answer, sizeof answer); break;
  }
  link->answer(answer);
  if (cmd != tools::OperatorCommand::kStatus) std::fprintf(stderr, "%s: UDP %s: %s\n", kProg, to_string(cmd), answer);
}

struct Loop {
  ControllerStack& stack;
  const canopen::Cia402Master& master;
  platform::PeriodicTimer& timer;
  tools::OperatorLink* link;
  DeltaKinematics kin;
  std::uint64_t single_flight_ticks;  // without --repeat-for: give up after this many ticks
  std::uint64_t repeat_until_ns;      // with --repeat-for: fly again until this time (monotonic), 0: once
  bool exit_on_fault;
  tools::TargetLink* targets;  // the target mode's receiver, or none
  tools::RunLog* log;          // --log, or none
};

/// After this tick: end the run, fly again, or go on.
bool run_over(Loop& L, std::uint64_t tick, Watch& w, FwReport& r) {
  Controller& c = L.stack.controller();
  const bool stopped = c.mode() == SequencerMode::kStopped && c.reset_report().state != ResetState::kResetting;
  if (c.mode() == SequencerMode::kDone) c.request_stop(StopReason::kFinished);
  if (r.signalled) return stopped || c.mode() == SequencerMode::kIdle;
  if (!stopped) return tick >= w.flight_start + L.single_flight_ticks;  // a flight that never ends
  const StopReason why = c.telemetry().stop_reason;
  if (why == StopReason::kFinished && platform::monotonic_now_ns() < L.repeat_until_ns) {
    char answer[tools::kMaxAnswerBytes];
    do_reset(c, tick, false, w, r, answer, sizeof answer);  // the next flight, back to back
    return false;
  }
  if (why == StopReason::kFinished) return true;
  return L.exit_on_fault && is_fault_stop(why);
}

bool any_enabled(const ControllerStack& stack) {
  for (const AxisFeedback& a : stack.controller().signals().feedback.axis)
    if (a.enabled) return true;
  return false;
}

/// After the last stop the controller commands every drive disabled; the drives say so a few
/// cycles later. Ticks on until they do (at most kDisableWaitTicks), so that the exit status
/// reads what the drives report, not the last command.
void wait_disabled(Loop& L, FwReport& r) {
  constexpr int kDisableWaitTicks = 200;
  for (int i = 0; i < kDisableWaitTicks && any_enabled(L.stack); ++i) {
    L.timer.wait_next();
    (void)L.stack.tick();
    ++r.ticks;
  }
}

/// The loop: sleep to the deadline, run one tick, count, serve the operator. Nothing allocates here.
FwReport fly(Loop& L) {
  FwReport r;
  Watch w;
  Controller& c = L.stack.controller();
  for (;;) {
    L.timer.wait_next();
    if (platform::stop_requested()) {
      // Every tick: a reset running when the signal came ends in enabling, which this then stops.
      r.signalled = true;
      c.request_stop(StopReason::kOperatorStop);
    }
    // Task failures are counted in the scheduler's statistics and reported below.
    (void)L.stack.tick();
    ++r.ticks;
    if (L.targets != nullptr) L.targets->publish_clock(c.telemetry().tick, c.telemetry().motion_time_s);
    if (L.master.operational()) {
      r.load_sum += L.master.stats().last_cycle_load;
      ++r.load_n;
    }
    observe(L.stack, L.kin, L.log, r);
    count_edges(c, r.ticks, w, r);
    if (!r.signalled) serve_operator(c, L.link, r.ticks, w, r);
    if (run_over(L, r.ticks, w, r)) break;
  }
  wait_disabled(L, r);
  return r;
}

void print_player(const game::Player& p, const tools::TargetLink& link) {
  const game::PlayerCounters& c = p.counters();
  const tools::TargetLinkCounters n = link.counters();
  std::printf(
      "  player: %llu detections over UDP (%llu into the player), %llu taken, %llu refused by the estimator; "
      "%llu serves, %llu plans (%llu without a hit), %llu targets sent (%llu dropped)\n",
      static_cast<unsigned long long>(n.detections), static_cast<unsigned long long>(n.detections_forwarded),
      static_cast<unsigned long long>(c.detections), static_cast<unsigned long long>(c.detections_refused),
      static_cast<unsigned long long>(c.serves), static_cast<unsigned long long>(c.plans),
      static_cast<unsigned long long>(c.plans_refused), static_cast<unsigned long long>(c.targets_sent),
      static_cast<unsigned long long>(c.targets_dropped));
}

void print_targets(const tools::TargetLink& link) {
  const tools::TargetLinkCounters n = link.counters();
  std::printf(
      "  targets over UDP: %llu datagrams, %llu passed to the controller, %llu acks sent; dropped %llu bad magic, "
      "%llu truncated, %llu bad length, %llu bad flags, %llu bad CRC, %llu bad version, %llu invalid, %llu stale, "
      "%llu duplicate, %llu reordered, %llu queue full\n",
      static_cast<unsigned long long>(n.datagrams), static_cast<unsigned long long>(n.forwarded),
      static_cast<unsigned long long>(n.acks_sent), static_cast<unsigned long long>(n.bad_magic),
      static_cast<unsigned long long>(n.truncated), static_cast<unsigned long long>(n.bad_length),
      static_cast<unsigned long long>(n.bad_flags), static_cast<unsigned long long>(n.bad_crc),
      static_cast<unsigned long long>(n.bad_version), static_cast<unsigned long long>(n.invalid),
      static_cast<unsigned long long>(n.stale), static_cast<unsigned long long>(n.duplicate),
      static_cast<unsigned long long>(n.reordered), static_cast<unsigned long long>(n.queue_full));
}

double ms(std::uint64_t ticks, double period_s) { return static_cast<double>(ticks) * period_s * 1000.0; }

void print_report(const FwReport& r, const ControllerStack& stack, const canopen::Cia402Master& master,
                  const platform::PeriodicTimer& timer, double period_s) {
  const ControllerTelemetry& t = stack.controller().telemetry();
  const canopen::MasterStats& ms_ = master.stats();
  const SchedulerStats& ss = stack.scheduler().stats();
  const std::string arm = t.stop_arm != 0 ? ", arm " + std::to_string(t.stop_arm) : "";
  std::printf("%s: %s (stop reason: %s%s)\n", kProg, r.completed ? "motion completed" : "motion not completed",
              to_string(t.stop_reason), arm.c_str());
  std::printf(
      "  motions: %llu started, %llu completed, %llu stopped; %llu fault(s) seen; resets: %llu accepted, "
      "%llu refused, %llu recovered, %llu failed\n",
      static_cast<unsigned long long>(r.motions_started), static_cast<unsigned long long>(r.motions_completed),
      static_cast<unsigned long long>(r.motions_stopped), static_cast<unsigned long long>(r.fault_events),
      static_cast<unsigned long long>(r.resets_accepted), static_cast<unsigned long long>(r.resets_refused),
      static_cast<unsigned long long>(r.resets_recovered), static_cast<unsigned long long>(r.resets_failed));
  if (r.fault_to_ready.n > 0) {
    std::printf("  recovery: fault to stopped %.0f ms (max %.0f), reset to ready %.0f ms (max %.0f)\n",
                ms(r.fault_to_stopped.last, period_s), ms(r.fault_to_stopped.max, period_s),
                ms(r.reset_to_ready.last, period_s), ms(r.reset_to_ready.max, period_s));
  }
  std::printf(
      "  ticks %llu, timer overruns %llu (%llu periods missed, max lateness %.1f us), tick overruns %llu, "
      "worst tick %.1f us\n",
      static_cast<unsigned long long>(r.ticks), static_cast<unsigned long long>(timer.overruns()),
      static_cast<unsigned long long>(timer.skipped_periods()), static_cast<double>(timer.max_lateness_ns()) / 1000.0,
      static_cast<unsigned long long>(ss.overruns), static_cast<double>(ss.exec.max_ns) / 1000.0);
  std::printf("  tracking error (encoders + forward kinematics): max %.3f mm\n", r.max_error_mm);
  std::printf(
      "  bus: %llu frames sent, %llu received, load %.1f %% per cycle (max %.1f %%), %llu malformed, %llu missed "
      "TPDOs\n",
      static_cast<unsigned long long>(ms_.frames_sent), static_cast<unsigned long long>(ms_.frames_received),
      100.0 * r.mean_load(), 100.0 * ms_.max_operational_load, static_cast<unsigned long long>(ms_.malformed_frames),
      static_cast<unsigned long long>(ms_.missed_tpdo));
}

nlohmann::ordered_json span_json(const Span& s, double period_s) {
  return {{"n", s.n}, {"last_ms", ms(s.last, period_s)}, {"max_ms", ms(s.max, period_s)}};
}

nlohmann::ordered_json player_json(const game::Player* p) {
  if (p == nullptr) return nullptr;
  const game::PlayerCounters& c = p->counters();
  return {{"detections", c.detections},
          {"detections_refused", c.detections_refused},
          {"serves", c.serves},
          {"plans", c.plans},
          {"plans_refused", c.plans_refused},
          {"targets_sent", c.targets_sent},
          {"targets_dropped", c.targets_dropped}};
}

Result<void> write_json(const std::string& path, const FwReport& r, const ControllerStack& stack,
                        const canopen::Cia402Master& master, const platform::PeriodicTimer& timer,
                        const tools::OperatorLink* link, const tools::TargetLink* targets, const game::Player* player,
                        double period_s) {
  if (path.empty()) return {};
  const canopen::MasterStats& ms_ = master.stats();
  nlohmann::ordered_json stops = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < kStopReasons; ++i) {
    if (r.stops[i] > 0) stops[to_string(static_cast<StopReason>(i))] = r.stops[i];
  }
  nlohmann::ordered_json kinds = nlohmann::ordered_json::object();
  for (std::size_t i = 1; i < kFaultKinds; ++i) kinds[to_string(static_cast<DriveFault>(i))] = r.axis_faults[i];
  const tools::OperatorLinkCounters u = link != nullptr ? link->counters() : tools::OperatorLinkCounters{};
  nlohmann::ordered_json t = nullptr;
  if (targets != nullptr) {
    const tools::TargetLinkCounters n = targets->counters();
    t = {{"datagrams", n.datagrams},
         {"forwarded", n.forwarded},
         {"acks_sent", n.acks_sent},
         {"bad_magic", n.bad_magic},
         {"truncated", n.truncated},
         {"bad_length", n.bad_length},
         {"bad_flags", n.bad_flags},
         {"bad_crc", n.bad_crc},
         {"bad_version", n.bad_version},
         {"invalid", n.invalid},
         {"stale", n.stale},
         {"duplicate", n.duplicate},
         {"reordered", n.reordered},
         {"queue_full", n.queue_full},
         {"events", n.events},
         {"unmatched", n.unmatched},
         {"sequence_resets", n.sequence_resets},
         {"detections", n.detections},
         {"detections_forwarded", n.detections_forwarded},
         {"not_taken", n.not_taken}};
  }
  const nlohmann::ordered_json j{
      {"completed", r.completed},
      {"stop_reason", to_string(stack.controller().telemetry().stop_reason)},
      {"motion_time_s", r.motion_time_s},
      {"max_position_error_mm", r.max_error_mm},
      {"ticks", r.ticks},
      {"timer_overruns", timer.overruns()},
      {"missed_cycles", timer.skipped_periods()},
      {"overruns", stack.scheduler().stats().overruns},
      {"bus_load_percent", 100.0 * r.mean_load()},
      {"bus_load_max_percent", 100.0 * ms_.max_operational_load},
      {"frames_sent", ms_.frames_sent},
      {"frames_received", ms_.frames_received},
      {"malformed_frames", ms_.malformed_frames},
      {"missed_tpdo", ms_.missed_tpdo},
      {"heartbeat_timeout_ms", static_cast<double>(master.heartbeat_timeout_us()) / 1000.0},
      {"heartbeat_timeouts", ms_.heartbeat_timeouts},
      {"motions_started", r.motions_started},
      {"motions_completed", r.motions_completed},
      {"motions_stopped", r.motions_stopped},
      {"stops", stops},
      {"fault_events", r.fault_events},
      {"drive_faults", kinds},
      {"drive_fault_events", r.axis_faults[static_cast<std::size_t>(DriveFault::kDriveFault)]},
      {"resets_accepted", r.resets_accepted},
      {"resets_refused", r.resets_refused},
      {"resets_recovered", r.resets_recovered},
      {"resets_failed", r.resets_failed},
      {"reset_signals", r.reset_signals},
      {"fault_resets_sent", ms_.fault_resets_sent},
      {"emcy_faults", ms_.emcy_faults},
      {"fault_to_stopped", span_json(r.fault_to_stopped, period_s)},
      {"reset_to_ready", span_json(r.reset_to_ready, period_s)},
      {"fault_to_ready", span_json(r.fault_to_ready, period_s)},
      {"udp", {{"datagrams", u.datagrams}, {"bad", u.bad}, {"commands", u.commands}, {"busy", u.busy}}},
      {"targets_udp", t},
      {"player", player_json(player)}};
  std::ofstream f(path);
  f << j.dump(2) << "\n";
  if (!f) return make_error(Status::kIoError, "cannot write '%s'", path.c_str());
  return {};
}

/// The exit status of a run that flew (see the top of the file).
int exit_status(const FwReport& r, const ControllerStack& stack) {
  for (const AxisFeedback& a : stack.controller().signals().feedback.axis) {
    if (a.enabled) {
      std::fprintf(stderr, "%s: error: a drive is still enabled at the end\n", kProg);
      return tools::kExitUncontrolled;
    }
  }
  const StopReason why = stack.controller().telemetry().stop_reason;
  if (r.completed && why == StopReason::kFinished) return 0;
  if (why == StopReason::kOperatorStop && (r.signalled || r.operator_stop)) return 0;
  return tools::kExitStopped;
}

Result<std::unique_ptr<tools::OperatorLink>> open_link(const FwOptions& o) {
  if (o.udp_port < 0) return std::unique_ptr<tools::OperatorLink>();
  Result<std::unique_ptr<tools::OperatorLink>> link = tools::OperatorLink::open(o.udp_address, o.udp_port);
  if (link.ok()) {
    std::fprintf(stderr, "%s: operator commands on UDP %s:%d (RESET, STOP, STATUS)\n", kProg, o.udp_address.c_str(),
                 (*link)->port());
  }
  return link;
}

Result<std::unique_ptr<tools::TargetLink>> open_targets(const FwSetup& s, ControllerStack& stack) {
  if (!s.targets || s.play) return std::unique_ptr<tools::TargetLink>();
  Controller& c = stack.controller();
  Result<std::unique_ptr<tools::TargetLink>> link =
      tools::TargetLink::open(s.targets_at.address, s.targets_at.port, c.target_inbox(), c.target_events());
  if (link.ok()) {
    std::fprintf(stderr, "%s: targets on UDP %s:%d, ready point (%.4f, %.4f, %.4f) m\n", kProg,
                 s.targets_at.address.c_str(), (*link)->port(), s.ready_m.x(), s.ready_m.y(), s.ready_m.z());
  }
  return link;
}

Result<std::unique_ptr<tools::BoardPlayer>> open_player(const FwSetup& s, ControllerStack& stack) {
  if (!s.play) return std::unique_ptr<tools::BoardPlayer>();
  Result<std::unique_ptr<tools::BoardPlayer>> b =
      tools::BoardPlayer::open(s.scene, s.params, game::PlayerConfig{}, stack, s.targets_at.address, s.targets_at.port);
  if (b.ok()) {
    std::fprintf(stderr, "%s: playing: camera detections on UDP %s:%d, ready point (%.4f, %.4f, %.4f) m\n", kProg,
                 s.targets_at.address.c_str(), (*b)->link().port(), s.ready_m.x(), s.ready_m.y(), s.ready_m.z());
  }
  return b;
}

/// The motion, or the target mode (approach the ready point, hold, take targets).
Result<void> start_stack(const FwSetup& s, ControllerStack& stack, const MotionPath& motion) {
  if (s.targets) return stack.start_targets(s.ready_m);
  const Result<void> loaded = stack.load_motion(motion);
  if (!loaded.ok()) return with_context(loaded.error(), "motion rejected");
  return stack.start();
}

Result<int> run(const FwOptions& o) {
  // The signals first: a SIGUSR1 or SIGTERM that comes while the motion is checked (seconds on a
  // slow board) is taken, not the default action that ends the process.
  platform::install_stop_signals();
  tools::install_reset_signal();
  auto store = std::make_unique<config::MotionStore>();  // large fixed-capacity object: off the stack, before the loop
  ROBOTENIS_ASSIGN_OR_RETURN(const FwSetup s, setup(o, *store));
  const MotionPath& motion = *store->path;
  Result<std::unique_ptr<can::SocketCanBus>> bus = open_drive_bus(o.iface, s.params);
  if (!bus.ok()) {
    tools::print_error(kProg, bus.error());
    return tools::kExitFailure;
  }
  Result<std::unique_ptr<tools::OperatorLink>> link = open_link(o);
  if (!link.ok()) {
    tools::print_error(kProg, link.error());
    return tools::kExitFailure;
  }
  auto master = std::make_unique<canopen::Cia402Master>(**bus);
  const Result<void> configured = master->configure(s.params, s.master);
  if (!configured.ok()) return with_context(configured.error(), "drive bus");
  static const platform::MonotonicClock clock;
  auto stack = std::make_unique<ControllerStack>();
  const Result<void> assembled = stack->assemble(s.params, s.controller, *master, clock);
  if (!assembled.ok()) return with_context(assembled.error(), "controller");
  // Declared after the stack, so destroyed (its thread joined) before the queues it uses.
  Result<std::unique_ptr<tools::TargetLink>> targets = open_targets(s, *stack);
  if (!targets.ok()) {
    tools::print_error(kProg, targets.error());
    return tools::kExitFailure;
  }
  Result<std::unique_ptr<tools::BoardPlayer>> board = open_player(s, *stack);
  if (!board.ok()) {
    if (board.error().code != Status::kIoError) return board.error();  // the scene or the player's set-up
    tools::print_error(kProg, board.error());
    return tools::kExitFailure;
  }
  tools::TargetLink* target_link = s.play ? &(*board)->link() : targets->get();
  const Result<void> started = start_stack(s, *stack, motion);
  if (!started.ok()) {
    if (started.error().code != Status::kNotReady) return started.error();  // the motion or the ready point
    tools::print_error(kProg, started.error());
    return tools::kExitFailure;
  }

  for (const std::string& w : platform::apply_realtime(s.realtime))
    std::fprintf(stderr, "%s: warning: %s\n", kProg, w.c_str());
  if (s.targets) {
    std::fprintf(stderr, "%s: on %s, target mode; enabling the drives\n", kProg, o.iface.c_str());
  } else {
    std::fprintf(stderr, "%s: on %s, %d segments, %.3f s; enabling the drives\n", kProg, o.iface.c_str(),
                 motion.segment_count(), motion.duration_s());
  }
  std::unique_ptr<tools::RunLog> run_log;
  if (!o.log.empty()) {
    Result<std::unique_ptr<tools::RunLog>> opened = tools::RunLog::open(o.log, s.params);
    if (!opened.ok()) return opened.error();
    run_log = std::move(*opened);
  }
  platform::PeriodicTimer timer(stack->period_ns());
  const double period = s.params.control_period_s;
  Loop loop{*stack,
            *master,
            timer,
            link->get(),
            DeltaKinematics(s.params),
            static_cast<std::uint64_t>((s.targets ? kMaxRepeatS : motion.duration_s() + kRunMarginS) / period),
            s.repeat_for_s > 0.0 ? platform::monotonic_now_ns() + static_cast<std::uint64_t>(s.repeat_for_s * 1e9) : 0,
            o.exit_on_fault,
            target_link,
            run_log.get()};
  const FwReport r = fly(loop);
  // The drives are disabled by the controlled stop already; a refused NMT stop changes nothing for the robot.
  (void)master->shutdown(clock.now_ns() / 1000U);

  print_report(r, *stack, *master, timer, period);
  if (s.play) print_player((*board)->player(), *target_link);
  if (s.targets) print_targets(*target_link);
  const game::Player* player = s.play ? &(*board)->player() : nullptr;
  ROBOTENIS_TRY(write_json(o.json, r, *stack, *master, timer, link->get(), target_link, player, period));
  if (run_log != nullptr) {
    ROBOTENIS_TRY(run_log->close());
    std::printf("  log: %llu ticks to %s", static_cast<unsigned long long>(run_log->written()), o.log.c_str());
    if (run_log->dropped() > 0) {
      std::printf(" (%llu lost: the writer fell behind; the log has gaps)",
                  static_cast<unsigned long long>(run_log->dropped()));
    }
    std::printf("\n");
  }
  if (o.fail_above_mm > 0.0 && r.max_error_mm > o.fail_above_mm) {
    std::fprintf(stderr, "%s: error: tracking error %.3f mm above the bound of %.3f mm\n", kProg, r.max_error_mm,
                 o.fail_above_mm);
    return tools::kExitFailure;
  }
  return exit_status(r, *stack);
}

}  // namespace

namespace {

int program(int argc, char** argv) {
  // The signals before anything else: a SIGUSR1 (RESET) or SIGTERM that comes while the program
  // starts (seconds on a slow board) is taken, not the default action that ends the process.
  platform::install_stop_signals();
  tools::install_reset_signal();
  CLI::App app{"robotenis-fw: the RoboTenis controller as a real-time Linux process on a SocketCAN bus"};
  FwOptions o;
  app.set_config("--config", "",
                 "read options from this TOML file first (e.g. /etc/robotenis/robotenis.toml): "
                 "each key an option's name without the dashes; the command line overrides it",
                 false);
  app.allow_config_extras(CLI::config_extras_mode::error);
  CLI::Option* can =
      app.add_option("--can", o.iface, "CAN interface (e.g. can0, vcan0); required but for --latency-test");
  app.add_option("--motion", o.motion.file, "motion file (default: the built-in table-tennis motion)");
  app.add_option("--vmax", o.motion.vmax, "speed limit of the motion [m/s] (default 4)");
  app.add_option("--amax", o.motion.amax, "acceleration limit of the motion [m/s^2] (default 98.1)");
  app.add_flag("--pass-through", o.motion.pass_through, "through the interior waypoints without stopping");
  app.add_option("--torque-margin", o.motion.torque_margin,
                 "share of the drives' torque limit a motion may need (default 0.9)");
  app.add_option("--time-scale", o.motion.time_scale,
                 "off (default: refuse a motion the drives cannot fly) or auto (slow what needs it)");
  app.add_option("--robot", o.robot, "robot file (reference-robot.toml format)");
  app.add_option("--drive-setup", o.drive_setup,
                 "drive set-up file: the SDO writes each drive gets at bring-up beyond the master's own, each read "
                 "back (e.g. /etc/robotenis/drives.toml; default: none)");
  app.add_option("--control", o.control, "control law: ffpd, ffpd-vel (default), pd-vel, pd");
  app.add_option("--model", o.model, "feed-forward model: full (default), lumped, massless");
  app.add_option("--priority", o.priority, "SCHED_FIFO priority, 0 for none (default 80)");
  app.add_option("--cpu", o.cpu, "pin to this CPU (default: no pinning)");
  app.add_option("--json", o.json, "write the run's figures as JSON");
  app.add_option("--log", o.log, "write every tick's telemetry as CSV (for robotenis identify --log)");
  app.add_option("--fail-above-mm", o.fail_above_mm, "exit 1 if the tracking error exceeds this [mm] (for tests)");
  app.add_option("--max-missed-tpdo", o.max_missed,
                 "consecutive cycles without a drive's feedback before the robot stops (default 3)");
  app.add_option("--heartbeat-timeout-ms", o.heartbeat_timeout_ms,
                 "a drive whose heartbeat is this late has failed [ms] (default 30: three of its 10 ms periods; "
                 "at most 1000)");
  app.add_option("--udp-port", o.udp_port, "take operator commands (RESET, STOP, STATUS) on this UDP port");
  app.add_option("--udp-address", o.udp_address, "the address the UDP port is bound to (default 127.0.0.1)");
  app.add_option("--repeat-for", o.repeat_for, "fly the motion again and again, back to back, for S seconds");
  app.add_option("--approach-speed", o.approach_speed,
                 "speed of the approach to the motion's start, after a reset too [m/s] (0.01..0.5, default 0.05)");
  app.add_flag("--exit-on-fault", o.exit_on_fault, "end at a fault stop (exit 3) instead of waiting for RESET");
  app.add_option("--targets-udp", o.targets_udp,
                 "take run-time targets on this UDP ADDR:PORT instead of flying a motion (docs/target-protocol.md)");
  app.add_option("--ready", o.ready, "with --targets-udp: the ready point X,Y,Z [m] (default 0,0,0.75)");
  app.add_flag("--play", o.play,
               "with --targets-udp: play table tennis: take the vision computer's camera detections on that port; "
               "the player sends the targets");
  app.add_option("--scene", o.scene, "with --play: the scene file (default: SPEC section 10; see scene.toml)");
  std::string latency;
  bool preflight = false;
  bool advisory = false;
  app.add_option("--latency-test", latency,
                 "run the 1 ms loop alone for SECONDS at --priority and --cpu and report its wake-up lateness "
                 "(exit 0 within the budget, 1 not)");
  app.add_flag("--preflight", preflight, "check the board before the first motion: pass/fail and the fix of each item");
  app.add_flag("--preflight-advisory", advisory, "with --preflight: report, but exit 0 even when an item fails");
  return tools::run_cli(app, argc, argv, kProg, [&]() -> Result<int> {
    tools::BoardCheckOptions b;
    b.iface = o.iface;
    b.robot = o.robot;
    b.json = o.json;
    b.priority = o.priority;
    b.cpu = o.cpu;
    if (!latency.empty()) {
      constexpr double kMaxLatencyTest_s = 86400.0;
      ROBOTENIS_ASSIGN_OR_RETURN(b.seconds,
                                 config::parse_in_range(latency, "--latency-test", 0.001, kMaxLatencyTest_s));
      return tools::run_latency_test_mode(b);
    }
    if (can->count() == 0)
      return make_error(Status::kInvalidArgument, "--can is required: the CAN interface (e.g. can0)");
    if (preflight) return tools::run_preflight_mode(b, advisory);
    return run(o);
  });
}

}  // namespace

int main(int argc, char** argv) {
  return robotenis::tools::guarded_main("robotenis-fw", [&] { return program(argc, argv); });
}
