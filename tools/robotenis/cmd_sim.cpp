// robotenis sim: the controller flying a motion against the software plant.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "config/motion_file.hpp"
#include "config/motion_request.hpp"
#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "config/targets_file.hpp"
#include "host_sim/fault_matrix.hpp"
#include "host_sim/simulation.hpp"
#include "outputs.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "tools/cli/cli_common.hpp"
#include "tools/cli/cli_main.hpp"
#include "tools/cli/plant_cli.hpp"
#ifdef ROBOTENIS_HAVE_MUJOCO
#include "host_sim/mujoco/mujoco_plant.hpp"
#endif

namespace robotenis::tools {
namespace {

struct SimCliOptions {
  std::string robot, control = "ffpd-vel", model = "full", log, plots, json, bus = "direct";
  std::string model_robot;       // --model-robot: the controller's robot file ("" = the plant's)
  config::MotionRequest motion;  // --motion, --vmax, --amax, --pass-through, --torque-margin, --time-scale
  PlantOptionText plant;
  std::string kp, kd, lead;
  std::string fault, fault_axis = "1", fault_at = "1.0";
  bool compare = false;
  bool fault_matrix = false;
  std::string targets, ready;  // the target mode: a stream to replay, the ready point
};

constexpr double kMaxLeadPeriods = 10.0;
constexpr double kEarliestFaultS = 0.1;  // the drives are up by then

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

/// How the run ended, as JSON (plant truth).
Json stop_json(const host_sim::StopReport& r, const std::string& stop_reason) {
  Json j{{"outcome", r.outcome},
         {"why", r.why},
         {"reason", r.reason.empty() ? Json(nullptr) : Json(r.reason)},
         {"stop_reason", stop_reason},
         {"fault_injected", r.fault_injected},
         {"injection_tick", r.fault_injected ? Json(r.injection_tick) : Json(nullptr)},
         {"detected_tick", r.detected ? Json(r.detected_tick) : Json(nullptr)},
         {"speed_at_detection_mps", r.speed_at_detection_mps},
         {"speed_at_disable_mps", r.speed_at_disable_mps},
         {"standstill", r.standstill},
         {"stop_time_s", r.stop_time_s},
         {"stop_distance_mm", r.stop_distance_mm},
         {"peak_stop_torque_Nm", r.peak_stop_torque_Nm},
         {"workspace_excursion_mm", r.workspace_excursion_mm},
         {"joint_excursion_deg", r.joint_excursion_rad * kRadToDeg},
         {"limit_touched", r.limit_touched},
         {"drive_states", r.drive_states}};
  return j;
}

/// The summary as a JSON object (the keys of the summary file: max_position_error_mm, ...).
Json summary_json(const host_sim::SimSummary& s) {
  Json j{{"control", s.control},
         {"kp_per_s", s.kp_per_s},
         {"kd", s.kd},
         {"model", s.model},
         {"completed", s.completed},
         {"outcome", s.stop.outcome},
         {"stop_reason", s.stop_reason},
         {"motion_duration_s", s.motion_duration_s},
         {"max_position_error_mm", s.max_position_error_mm},
         {"rms_position_error_mm", s.rms_position_error_mm},
         {"peak_speed_mps", s.peak_speed_mps},
         {"peak_accel_g", s.peak_accel_g},
         {"peak_enabling_torque_Nm", s.peak_enabling_torque_Nm},
         {"peak_torque_Nm", s.peak_torque_Nm},
         {"saturated_ticks", s.saturated_ticks},
         {"velocity_clamped_ticks", s.clamped_ticks},
         {"overruns", s.overruns},
         {"ticks", s.ticks},
         {"realtime_factor", s.realtime_factor}};
  Json segments = Json::array();
  for (const host_sim::SegmentError& e : s.segments) segments.push_back({{"max_mm", e.max_mm}, {"rms_mm", e.rms_mm}});
  j["segments"] = segments;
  j["bus"] = s.bus;
  if (s.bus == "can") {
    j["bus_load_percent"] = s.can.load_percent;
    j["bus_load_max_percent"] = s.can.load_max_percent;
    j["bus_frames_sent"] = s.can.frames_sent;
    j["bus_frames_received"] = s.can.frames_received;
    j["bus_malformed_frames"] = s.can.malformed;
    j["bus_missed_tpdo"] = s.can.missed_tpdo;
    j["bus_sdo_transfers"] = s.can.sdo_transfers;
  }
  Json tasks = Json::array();
  for (const host_sim::TaskTiming& t : s.tasks) {
    tasks.push_back({{"name", t.name}, {"min_us", t.min_us}, {"mean_us", t.mean_us}, {"max_us", t.max_us}});
  }
  j["tasks"] = tasks;
  j["stop"] = stop_json(s.stop, s.stop_reason);
  return j;
}

/// How the run ended: the outcome, and for a stop what it did (plant truth).
void print_stop(const host_sim::SimSummary& s) {
  const host_sim::StopReport& r = s.stop;
  std::printf("  outcome: %s%s%s\n", r.outcome.c_str(), r.why.empty() ? "" : ": ", r.why.c_str());
  if (!r.reason.empty()) std::printf("  reason: %s: %s\n", r.reason.c_str(), host_sim::reason_text(r.reason));
  if (r.fault_injected)
    std::printf("  fault injected at tick %llu\n", static_cast<unsigned long long>(r.injection_tick));
  if (r.detected) {
    std::printf(
        "  stop from tick %llu at %.3f m/s: %s after %.3f s and %.1f mm, peak torque %.1f N m during the stop\n",
        static_cast<unsigned long long>(r.detected_tick), r.speed_at_detection_mps,
        r.standstill ? "standstill" : "STILL MOVING", r.stop_time_s, r.stop_distance_mm, r.peak_stop_torque_Nm);
    std::printf("  platform speed when every drive was off: %.3f m/s\n", r.speed_at_disable_mps);
  }
  std::printf("  largest excursion: %.1f mm outside the workspace, %.2f deg beyond the joint limits%s\n",
              r.workspace_excursion_mm, r.joint_excursion_rad * kRadToDeg, r.limit_touched ? " (LIMIT TOUCHED)" : "");
  std::printf("  drives at the end: %s%s\n", r.drive_states.c_str(),
              s.completed || s.drives_disabled_at_end ? "" : " (NOT ALL DISABLED)");
}

void print_summary(const host_sim::SimSummary& s) {
  std::printf("RoboTenis simulation: control %s (Kp %g /s, Kd %g), model %s, %s\n", s.control.c_str(), s.kp_per_s, s.kd,
              s.model.c_str(), s.completed ? "motion completed" : ("STOPPED: " + s.stop_reason).c_str());
  std::printf("  motion %.3f s, %llu ticks of %g ms, %.0fx faster than real time\n", s.motion_duration_s,
              static_cast<unsigned long long>(s.ticks), 1000.0 * s.period_s, s.realtime_factor);
  std::printf("  position error   max %.3f mm   rms %.3f mm\n", s.max_position_error_mm, s.rms_position_error_mm);
  std::printf("  peak speed %.3f m/s, peak acceleration %.2f g\n", s.peak_speed_mps, s.peak_accel_g);
  for (std::size_t i = 0; i < 3; ++i) {
    std::printf("  drive %zu: peak torque %7.2f N m, %llu ticks torque-saturated, %llu ticks velocity-clamped\n", i + 1,
                s.peak_torque_Nm[i], static_cast<unsigned long long>(s.saturated_ticks[i]),
                static_cast<unsigned long long>(s.clamped_ticks[i]));
  }
  std::printf("  segment  max error [mm]  rms error [mm]\n");
  for (std::size_t k = 0; k < s.segments.size(); ++k) {
    std::printf("  %7zu  %14.3f  %14.3f\n", k + 1, s.segments[k].max_mm, s.segments[k].rms_mm);
  }
  std::printf("  task         min [us]  mean [us]  max [us]\n");
  for (const auto& t : s.tasks) {
    std::printf("  %-11s %9.2f %10.2f %9.2f\n", t.name.c_str(), t.min_us, t.mean_us, t.max_us);
  }
  std::printf("  deadline overruns: %llu\n", static_cast<unsigned long long>(s.overruns));
  if (s.bus == "can") {
    std::printf(
        "  CAN bus: load %.1f %% of 1 Mbit/s per 1 ms cycle (busiest cycle %.1f %%)\n"
        "           %llu frames sent, %llu received, %llu malformed, %llu missed TPDOs, %llu SDO transfers\n",
        s.can.load_percent, s.can.load_max_percent, static_cast<unsigned long long>(s.can.frames_sent),
        static_cast<unsigned long long>(s.can.frames_received), static_cast<unsigned long long>(s.can.malformed),
        static_cast<unsigned long long>(s.can.missed_tpdo), static_cast<unsigned long long>(s.can.sdo_transfers));
  }
  print_stop(s);
}

/// The files a run writes, from the options: --json, --log, and in --plots the CSV, JSON and figures.
std::vector<std::string> output_files(const SimCliOptions& o) {
  std::vector<std::string> files;
  if (!o.json.empty()) files.push_back(o.json);
  if (!o.log.empty()) files.push_back(o.log);
  if (!o.plots.empty()) {
    for (const char* f : {"run.csv", "compare.json", "position.png", "position_error.png", "speed.png", "torques.png",
                          "comparison.png", "summary.json", "targets.png", "targets_error.png"}) {
      files.push_back(o.plots + "/" + f);
    }
  }
  return files;
}

/// A refused run leaves no output behind: a file it would have written that
/// holds a previous run's results is removed (only regular files are touched).
void remove_stale_outputs(const SimCliOptions& o) {
  for (const std::string& f : output_files(o)) {
    struct stat st {};
    if (::lstat(f.c_str(), &st) == 0 && S_ISREG(st.st_mode)) (void)std::remove(f.c_str());
  }
}

/// --fault, --fault-axis, --fault-at (only with --bus can, within the motion).
Result<host_sim::BusFault> parse_fault(const SimCliOptions& o, host_sim::SimBus bus, const MotionPath& motion) {
  host_sim::BusFault f;
  if (o.fault.empty()) return f;
  if (bus != host_sim::SimBus::kCan) return make_error(Status::kInvalidArgument, "--fault needs --bus can");
  const Result<host_sim::BusFault::Kind> kind = host_sim::parse_bus_fault(o.fault);
  if (!kind.ok()) return with_context(kind.error(), "--fault");
  if (*kind == host_sim::BusFault::Kind::kTargetStreamStop) {
    return make_error(Status::kInvalidArgument,
                      "--fault: 'target-stream-stop' concerns the target mode: give the stream with --targets");
  }
  f.kind = *kind;
  ROBOTENIS_ASSIGN_OR_RETURN(const double axis, config::parse_number(o.fault_axis, "--fault-axis"));
  if (axis != 1.0 && axis != 2.0 && axis != 3.0) {
    return make_error(Status::kInvalidArgument, "--fault-axis: must be 1, 2 or 3, got %s", o.fault_axis.c_str());
  }
  f.axis = static_cast<int>(axis);
  ROBOTENIS_ASSIGN_OR_RETURN(f.at_s, config::parse_nonnegative(o.fault_at, "--fault-at"));
  if (f.at_s < kEarliestFaultS) {
    return make_error(Status::kInvalidArgument, "--fault-at: %s s is before the drives are up (give at least 0.1 s)",
                      o.fault_at.c_str());
  }
  if (f.at_s > motion.duration_s()) {
    return make_error(Status::kInvalidArgument, "--fault-at: %s s is after the end of the motion (%f s)",
                      o.fault_at.c_str(), motion.duration_s());
  }
  return f;
}

/// The controller's configuration from the options: law, model, gains, lead. The gains are the
/// controller's robot file's ([control], of --model-robot when given), which --kp / --kd override.
Result<ControllerConfig> controller_config(const SimCliOptions& o, const RobotParams& params,
                                           const std::optional<RobotParams>& model_robot) {
  ControllerConfig c = controller_config_for(model_robot ? *model_robot : params);
  ROBOTENIS_ASSIGN_OR_RETURN(c.gains.form, config::parse_control(o.control));
  ROBOTENIS_ASSIGN_OR_RETURN(c.model, config::parse_model(o.model));
  ROBOTENIS_ASSIGN_OR_RETURN(c.torque_margin, config::parse_torque_margin(o.motion));
  if (!o.kp.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(c.gains.kp_per_s, config::parse_nonnegative(o.kp, "--kp"));
  }
  if (!o.kd.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(c.gains.kd, config::parse_nonnegative(o.kd, "--kd"));
  }
  if (!o.lead.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(
        const double lead_s, config::parse_in_range(o.lead, "--lead", 0.0, kMaxLeadPeriods * params.control_period_s));
    c.feedforward_lead_periods = lead_s / params.control_period_s;
  }
  return c;
}

/// Everything a run needs, checked before anything runs.
struct SimSetup {
  RobotParams params;
  host_sim::SimOptions options;
};

/// --model-robot FILE: the controller's own robot file, a model of the plant's robot.
Result<void> load_model_robot(const SimCliOptions& o, const RobotParams& robot, host_sim::SimOptions& options) {
  if (o.model_robot.empty()) return {};
  ROBOTENIS_ASSIGN_OR_RETURN(const RobotParams model, config::load_robot_file(o.model_robot));
  ROBOTENIS_TRY(config::check_model_robot(robot, model, "--model-robot"));
  options.model_robot = model;
  std::printf("the controller's model: %s (m_a %.4g kg, I_t %.4g kg m^2, m_b %.4g kg, m_c %.4g kg)\n",
              o.model_robot.c_str(), model.inertia.arm_mass_kg, model.inertia.arm_motor_inertia_kgm2,
              model.inertia.forearm_mass_kg, model.inertia.platform_mass_kg);
  return {};
}

Result<SimSetup> setup(const SimCliOptions& o, config::MotionStore& motion) {
  SimSetup s;
  ROBOTENIS_ASSIGN_OR_RETURN(s.params, config::load_robot(o.robot));
  ROBOTENIS_TRY(load_model_robot(o, s.params, s.options));
  ROBOTENIS_TRY(config::build_motion(o.motion, s.params, motion));
  const std::string scaled = config::describe_scaling(motion);
  if (!scaled.empty()) std::printf("%s\n", scaled.c_str());
  ROBOTENIS_ASSIGN_OR_RETURN(s.options.controller, controller_config(o, s.params, s.options.model_robot));
  if (o.bus == "can") {
    s.options.bus = host_sim::SimBus::kCan;
  } else if (o.bus != "direct") {
    return make_error(Status::kInvalidArgument, "--bus: '%s' is not one of direct, can", o.bus.c_str());
  }
  if (!o.fault_matrix) {
    ROBOTENIS_ASSIGN_OR_RETURN(s.options.fault, parse_fault(o, s.options.bus, *motion.path));
  }
  ROBOTENIS_ASSIGN_OR_RETURN(s.options.plant, parse_plant_options(o.plant, s.params, mujoco_engine_maker()));
  const std::string plant = describe_plant(s.options.plant);
  if (!plant.empty()) std::printf("%s\n", plant.c_str());
  if (o.compare && !o.log.empty()) {
    return make_error(Status::kInvalidArgument, "--log goes with a single run, not with --compare");
  }
  if (o.fault_matrix) {
    if (o.compare) return make_error(Status::kInvalidArgument, "--fault-matrix and --compare are separate runs");
    if (!o.fault.empty()) return make_error(Status::kInvalidArgument, "--fault-matrix injects every fault: no --fault");
    if (!o.log.empty() || !o.plots.empty()) {
      return make_error(Status::kInvalidArgument, "--fault-matrix writes --json only, no --log or --plots");
    }
    s.options.bus = host_sim::SimBus::kCan;  // faults are injected over the CAN stack
  }
  ROBOTENIS_TRY(check_output_file(o.log, "--log"));
  ROBOTENIS_TRY(check_output_file(o.json, "--json"));
  ROBOTENIS_TRY(check_plot_dir(o.plots));
  return s;
}

Result<int> run_compare(const SimCliOptions& o, const SimSetup& setup, const MotionPath& motion) {
  struct Case {
    ControlForm form;
    DynamicsModel model;
  };
  const Case cases[] = {
      {ControlForm::kPd, DynamicsModel::kFull},        {ControlForm::kPdVel, DynamicsModel::kFull},
      {ControlForm::kFfpd, DynamicsModel::kMassless},  {ControlForm::kFfpd, DynamicsModel::kLumped},
      {ControlForm::kFfpd, DynamicsModel::kFull},      {ControlForm::kFfpdVel, DynamicsModel::kMassless},
      {ControlForm::kFfpdVel, DynamicsModel::kLumped}, {ControlForm::kFfpdVel, DynamicsModel::kFull},
  };
  Json runs = Json::array();
  int status = 0;  // the worst of the runs: 4 above 3 above 0
  std::printf("%-9s %-10s %14s %14s %18s %-15s %s\n", "control", "model", "max err [mm]", "rms err [mm]",
              "peak torque [N m]", "outcome", "completed");
  for (const Case& c : cases) {
    host_sim::SimOptions opt = setup.options;
    opt.controller.gains.form = c.form;
    opt.controller.model = c.model;
    opt.record_log = false;
    host_sim::SimSummary s;
    const Result<void> r = host_sim::run_simulation(setup.params, motion, opt, s, nullptr);
    if (!r.ok()) return with_context(r.error(), "simulation refused");
    if (c.form == ControlForm::kPd || c.form == ControlForm::kPdVel) s.model = "none";
    const double peak = std::max({s.peak_torque_Nm[0], s.peak_torque_Nm[1], s.peak_torque_Nm[2]});
    std::printf("%-9s %-10s %14.3f %14.3f %18.2f %-15s %s\n", s.control.c_str(), s.model.c_str(),
                s.max_position_error_mm, s.rms_position_error_mm, peak, s.stop.outcome.c_str(),
                s.completed ? "yes" : s.stop_reason.c_str());
    runs.push_back(summary_json(s));
    status = std::max(status, exit_status(s.stop));
  }
  const std::string json_path = !o.json.empty() ? o.json : (o.plots.empty() ? "" : o.plots + "/compare.json");
  if (!json_path.empty()) {
    const Result<void> w = write_json(json_path, runs);
    if (!w.ok()) return run_time_failure(w.error());
  }
  if (!o.plots.empty()) {
    const Result<void> p = run_plotter("plot_run.py", {"--compare", json_path, o.plots});
    if (!p.ok()) return run_time_failure(p.error());
    std::printf("plots: %s/comparison.png\n", o.plots.c_str());
  }
  return status;
}

Result<int> run_single(const SimCliOptions& o, const SimSetup& setup, const MotionPath& motion) {
  std::vector<host_sim::LogRow> log;
  const bool want_log = !o.log.empty() || !o.plots.empty();
  host_sim::SimSummary s;
  const Result<void> r = host_sim::run_simulation(setup.params, motion, setup.options, s, want_log ? &log : nullptr);
  if (!r.ok()) return with_context(r.error(), "simulation refused");
  print_summary(s);
  if (!o.json.empty()) {
    const Result<void> w = write_json(o.json, summary_json(s));
    if (!w.ok()) return run_time_failure(w.error());
  }
  std::string log_path = o.log;
  if (!o.plots.empty() && log_path.empty()) log_path = o.plots + "/run.csv";
  if (!log_path.empty()) {
    const Result<void> w = host_sim::write_log_csv(log_path, log);
    if (!w.ok()) return run_time_failure(w.error());
  }
  if (!o.log.empty()) std::printf("log: %s\n", o.log.c_str());
  if (!o.plots.empty()) {
    const Result<void> p = run_plotter("plot_run.py", {log_path, o.plots});
    if (!p.ok()) return run_time_failure(p.error());
    std::printf("plots: %s/position.png, position_error.png, speed.png, torques.png\n", o.plots.c_str());
  }
  if (!s.completed) std::fprintf(stderr, "robotenis: the motion was not completed: %s\n", s.stop_reason.c_str());
  return exit_status(s.stop);
}

Json cell_json(const host_sim::MatrixCell& c) {
  const host_sim::StopReport& r = c.stop;
  const bool na = c.outcome == "not_applicable";
  Json j{{"fault", c.fault},
         {"drive", c.drive > 0 ? Json(c.drive) : Json("all")},
         {"phase", c.phase},
         {"injection_tick", na ? Json(nullptr) : Json(c.injection_tick)},
         {"detected_tick", r.detected ? Json(r.detected_tick) : Json(nullptr)},
         {"stop_reason", c.stop_reason},
         {"stop_time_s", r.stop_time_s},
         {"stop_distance_mm", r.stop_distance_mm},
         {"speed_at_detection_mps", r.speed_at_detection_mps},
         {"peak_torque_Nm", c.peak_torque_Nm},
         {"max_position_error_mm", c.max_position_error_mm},
         {"peak_stop_torque_Nm", r.peak_stop_torque_Nm},
         {"workspace_excursion_mm", r.workspace_excursion_mm},
         {"joint_excursion_deg", r.joint_excursion_rad * kRadToDeg},
         {"limit_touched", r.limit_touched},
         {"drive_states", r.drive_states},
         {"outcome", c.outcome},
         {"reason", c.reason.empty() ? Json(nullptr) : Json(c.reason)},
         {"why", na ? c.not_applicable : r.why}};
  return j;
}

void print_cell(const host_sim::MatrixCell& c) {
  const host_sim::StopReport& r = c.stop;
  if (c.outcome == "not_applicable") {
    std::printf("| %-16s | %-3s | %-11s | %s | not_applicable | %s |\n", c.fault.c_str(), "all", c.phase.c_str(),
                "- | - | - | - | - | - | - | - | - | -", c.not_applicable.c_str());
    return;
  }
  char detected[24] = "-";
  if (r.detected)
    (void)std::snprintf(detected, sizeof detected, "%llu", static_cast<unsigned long long>(r.detected_tick));
  std::printf(
      "| %-16s | %-3s | %-11s | %5llu | %5s | %-24s | %5.3f | %6.1f | %5.3f | %5.1f | %6.1f | %5.1f | %5.2f | %-15s | "
      "%s |\n",
      c.fault.c_str(), c.drive > 0 ? std::to_string(c.drive).c_str() : "all", c.phase.c_str(),
      static_cast<unsigned long long>(c.injection_tick), detected, c.stop_reason.empty() ? "-" : c.stop_reason.c_str(),
      r.stop_time_s, r.stop_distance_mm, r.speed_at_disable_mps, c.peak_torque_Nm, c.max_position_error_mm,
      r.workspace_excursion_mm, r.joint_excursion_rad * kRadToDeg, c.outcome.c_str(),
      r.why.empty() ? r.drive_states.c_str() : (c.reason + ": " + r.why).c_str());
  (void)std::fflush(stdout);
}

Result<int> run_matrix(const SimCliOptions& o, const SimSetup& setup, const MotionPath& motion) {
  std::printf(
      "| fault            | drv | phase       | inject | stop  | stop reason              | stop s | stop mm | off m/s "
      "|"
      " peak Nm | err mm | out mm | out deg | outcome         | why (uncontrolled) or drives at the end |\n"
      "|------------------|-----|-------------|--------|-------|--------------------------|--------|---------|---------"
      "|"
      "---------|--------|--------|---------|-----------------|------|\n");
  ROBOTENIS_ASSIGN_OR_RETURN(const host_sim::FaultMatrix m,
                             host_sim::run_fault_matrix(setup.params, motion, setup.options, print_cell));
  Json cells = Json::array();
  std::size_t uncontrolled = 0, not_obeying = 0;
  for (const host_sim::MatrixCell& c : m.cells) {
    cells.push_back(cell_json(c));
    uncontrolled += c.outcome == "uncontrolled" ? 1U : 0U;
    not_obeying += c.reason == host_sim::kReasonDriveNotObeying ? 1U : 0U;
  }
  std::printf("uncontrolled: %zu with reason %s (%s), %zu with reason %s\n", not_obeying,
              host_sim::kReasonDriveNotObeying, host_sim::reason_text(host_sim::kReasonDriveNotObeying),
              uncontrolled - not_obeying, host_sim::kReasonStopFailed);
  std::printf(
      "%zu cells, %zu uncontrolled; phases from the nominal run: enabling tick %llu, approach %llu, motion %llu,"
      " peak speed %.3f m/s at tick %llu, peak torque at tick %llu\n",
      m.cells.size(), uncontrolled, static_cast<unsigned long long>(m.instants.enabling_tick),
      static_cast<unsigned long long>(m.instants.approach_tick),
      static_cast<unsigned long long>(m.instants.motion_tick), m.nominal_peak_speed_mps,
      static_cast<unsigned long long>(m.instants.peak_speed_tick),
      static_cast<unsigned long long>(m.instants.peak_torque_tick));
  if (!o.json.empty()) {
    const Result<void> w = write_json(o.json, cells);
    if (!w.ok()) return run_time_failure(w.error());
  }
  return uncontrolled > 0 ? kExitUncontrolled : 0;
}

/// The target mode's options, checked before anything runs.
struct TargetSetup {
  SimSetup sim;
  Vec3 ready = Vec3(0.0, 0.0, 0.75);
  std::vector<host_sim::SimTarget> targets;
};

Result<TargetSetup> setup_targets(const SimCliOptions& o) {
  if (!o.motion.file.empty() || o.motion.pass_through || o.motion.time_scale != "off" || o.compare || o.fault_matrix) {
    return make_error(Status::kInvalidArgument,
                      "--targets replaces the motion: no --motion, --pass-through, --time-scale, --compare or "
                      "--fault-matrix with it");
  }
  TargetSetup t;
  if (!o.fault.empty()) {
    // The one fault of the target mode: the stream stops at --fault-at (motion clock).
    if (o.fault != "target-stream-stop") {
      return make_error(Status::kInvalidArgument,
                        "--fault: with --targets only 'target-stream-stop' (the bus faults fly a motion), got '%s'",
                        o.fault.c_str());
    }
    t.sim.options.fault.kind = host_sim::BusFault::Kind::kTargetStreamStop;
    ROBOTENIS_ASSIGN_OR_RETURN(t.sim.options.fault.at_s, config::parse_nonnegative(o.fault_at, "--fault-at"));
  }
  ROBOTENIS_ASSIGN_OR_RETURN(t.sim.params, config::load_robot(o.robot));
  ROBOTENIS_TRY(load_model_robot(o, t.sim.params, t.sim.options));
  ROBOTENIS_ASSIGN_OR_RETURN(const std::vector<config::TargetLine> lines, config::load_targets_file(o.targets));
  for (const config::TargetLine& l : lines) t.targets.push_back({l.t_send_s, l.request});
  if (!o.ready.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(t.ready, config::parse_point(o.ready, "--ready"));
  }
  const Result<Vec3> alpha = DeltaKinematics(t.sim.params).inverse_checked(t.ready);
  if (!alpha.ok()) return with_context(alpha.error(), "--ready");
  ROBOTENIS_ASSIGN_OR_RETURN(t.sim.options.controller, controller_config(o, t.sim.params, t.sim.options.model_robot));
  TargetPlannerConfig& planner = t.sim.options.controller.targets;
  ROBOTENIS_ASSIGN_OR_RETURN(planner.v_max_m_s, config::parse_positive(o.motion.vmax, "--vmax"));
  ROBOTENIS_ASSIGN_OR_RETURN(planner.a_max_m_s2, config::parse_positive(o.motion.amax, "--amax"));
  ROBOTENIS_ASSIGN_OR_RETURN(planner.torque_margin,
                             config::parse_in_range(o.motion.torque_margin, "--torque-margin", 0.0, 1.0));
  if (planner.torque_margin == 0.0) {
    return make_error(Status::kInvalidArgument, "--torque-margin: must be > 0 with --targets (every plan is checked)");
  }
  if (o.bus == "can") {
    t.sim.options.bus = host_sim::SimBus::kCan;
  } else if (o.bus != "direct") {
    return make_error(Status::kInvalidArgument, "--bus: '%s' is not one of direct, can", o.bus.c_str());
  }
  ROBOTENIS_ASSIGN_OR_RETURN(t.sim.options.plant, parse_plant_options(o.plant, t.sim.params, mujoco_engine_maker()));
  ROBOTENIS_TRY(check_output_file(o.log, "--log"));
  ROBOTENIS_TRY(check_output_file(o.json, "--json"));
  ROBOTENIS_TRY(check_plot_dir(o.plots));
  return t;
}

Json targets_json(const host_sim::SimSummary& s) {
  Json list = Json::array();
  for (const host_sim::TargetOutcome& t : s.targets) {
    const bool met = t.status == "met";
    list.push_back({{"status", t.status},
                    {"reason", t.reason},
                    {"arrival_position_error_mm", met ? Json(t.arrival_position_error_mm) : Json(nullptr)},
                    {"arrival_velocity_error_mps", met ? Json(t.arrival_velocity_error_mps) : Json(nullptr)}});
  }
  return list;
}

void print_targets(const host_sim::SimSummary& s, const std::vector<host_sim::SimTarget>& targets) {
  std::printf("  targets: %u met, %u superseded, %u rejected; planning and validation at most %.1f us a tick\n",
              s.targets_met, s.targets_superseded, s.targets_rejected, s.replan_us_max);
  std::printf("  target  t_send  t_arrive  status      arrival error [mm]  [m/s]   reason\n");
  for (std::size_t i = 0; i < s.targets.size(); ++i) {
    const host_sim::TargetOutcome& t = s.targets[i];
    if (t.status == "met") {
      std::printf("  %6zu  %6.3f  %8.3f  %-10s  %18.3f  %6.4f\n", i + 1, targets[i].t_send_s,
                  targets[i].request.t_arrive_s, t.status.c_str(), t.arrival_position_error_mm,
                  t.arrival_velocity_error_mps);
    } else {
      std::printf("  %6zu  %6.3f  %8.3f  %-10s  %18s  %6s   %s\n", i + 1, targets[i].t_send_s,
                  targets[i].request.t_arrive_s, t.status.c_str(), "-", "-", t.reason.c_str());
    }
  }
}

Result<int> run_targets(const SimCliOptions& o) {
  ROBOTENIS_ASSIGN_OR_RETURN(TargetSetup t, setup_targets(o));
  static const platform::MonotonicClock wall_clock;  // task timings, the planning time, the real-time factor
  t.sim.options.wall_clock = &wall_clock;
  std::vector<host_sim::LogRow> log;
  const bool want_log = !o.log.empty() || !o.plots.empty();
  host_sim::SimSummary s;
  const Result<void> r =
      host_sim::run_target_simulation(t.sim.params, t.ready, t.targets, t.sim.options, s, want_log ? &log : nullptr);
  if (!r.ok()) return with_context(r.error(), "simulation refused");
  print_summary(s);
  print_targets(s, t.targets);
  Json j = summary_json(s);
  j["targets"] = targets_json(s);
  j["targets_met"] = s.targets_met;
  j["targets_rejected"] = s.targets_rejected;
  j["targets_superseded"] = s.targets_superseded;
  j["replan_us_max"] = s.replan_us_max;
  const std::string json_path = !o.json.empty() ? o.json : (o.plots.empty() ? "" : o.plots + "/summary.json");
  if (!json_path.empty()) {
    const Result<void> w = write_json(json_path, j);
    if (!w.ok()) return run_time_failure(w.error());
  }
  std::string log_path = o.log;
  if (!o.plots.empty() && log_path.empty()) log_path = o.plots + "/run.csv";
  if (!log_path.empty()) {
    const Result<void> w = host_sim::write_log_csv(log_path, log, true);
    if (!w.ok()) return run_time_failure(w.error());
  }
  if (!o.log.empty()) std::printf("log: %s\n", o.log.c_str());
  if (!o.plots.empty()) {
    const Result<void> p = run_plotter("plot_run.py", {"--targets", log_path, o.targets, json_path, o.plots});
    if (!p.ok()) return run_time_failure(p.error());
    std::printf("plots: %s/targets.png, targets_error.png\n", o.plots.c_str());
  }
  if (!s.completed) std::fprintf(stderr, "robotenis: the target run was not completed: %s\n", s.stop_reason.c_str());
  return exit_status(s.stop);
}

Result<int> run_sim_checked(const SimCliOptions& o) {
  if (!o.targets.empty()) return run_targets(o);
  auto store = std::make_unique<config::MotionStore>();  // large fixed-capacity object: off the stack
  ROBOTENIS_ASSIGN_OR_RETURN(SimSetup s, setup(o, *store));
  const MotionPath& motion = *store->path;
  static const platform::MonotonicClock wall_clock;  // task timings and the real-time factor
  s.options.wall_clock = &wall_clock;
  if (o.fault_matrix) return run_matrix(o, s, motion);
  return o.compare ? run_compare(o, s, motion) : run_single(o, s, motion);
}

Result<int> run_sim(const SimCliOptions& o) {
  const Result<int> r = run_sim_checked(o);
  if (!r.ok()) remove_stale_outputs(o);  // refused: nothing of a previous run may look like this one's
  return r;
}

std::string fault_help() {
  std::string h = "with --bus can, a fault to inject:";
  std::size_t n = 0;
  const host_sim::FaultKindInfo* kinds = host_sim::fault_kinds(n);
  for (std::size_t i = 0; i < n; ++i) {
    h += std::string(i == 0 ? " " : "; ") + kinds[i].name + " (" +
         (kinds[i].not_applicable != nullptr ? std::string("not applicable: ") + kinds[i].not_applicable
                                             : std::string(kinds[i].description)) +
         ")";
  }
  return h;
}

}  // namespace

EngineMaker mujoco_engine_maker() {
#ifdef ROBOTENIS_HAVE_MUJOCO
  return &mujoco::mujoco_engine_factory;
#else
  return nullptr;
#endif
}

void add_sim_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<SimCliOptions>();
  CLI::App* sim =
      app.add_subcommand("sim", "Fly a motion (default: the table-tennis motion) against the simulated robot");
  sim->add_option("--motion", o->motion.file, "motion file (default: the built-in 20-segment table-tennis motion)");
  sim->add_option("--vmax", o->motion.vmax, "speed limit of the motion [m/s] (default 4)");
  sim->add_option("--amax", o->motion.amax, "acceleration limit of the motion [m/s^2] (default 98.1)");
  sim->add_flag("--pass-through", o->motion.pass_through,
                "through the interior waypoints without stopping (default: rest to rest, the 4-5-6-7 motion)");
  sim->add_option("--torque-margin", o->motion.torque_margin,
                  "share of the drives' torque limit a motion may need (default 0.9)");
  sim->add_option("--time-scale", o->motion.time_scale,
                  "off (default: refuse a motion the drives cannot fly) or auto (slow what needs it)");
  sim->add_option("--control", o->control,
                  "control law: ffpd (seed eq. 11), ffpd-vel (eq. 11 + desired velocity, default), pd-vel, pd (plain)");
  sim->add_option("--model", o->model, "feed-forward model: full (default), lumped, massless");
  sim->add_option("--kp", o->kp,
                  "position gain Kp [1/s] (default: the robot file's control.kp_per_s, 400 if not given)");
  sim->add_option("--kd", o->kd, "velocity-error gain Kd [-] (default: the robot file's control.kd, 2 if not given)");
  sim->add_option("--lead", o->lead,
                  "feed-forward lead [s] (default 1.5 control periods: one tick of bus delay + half a tick)");
  sim->add_option("--bus", o->bus,
                  "drive bus: direct (in-process drives, default) or can (CiA 402 over an in-memory CAN bus)");
  sim->add_option("--fault", o->fault, fault_help());
  sim->add_option("--fault-axis", o->fault_axis, "the drive (1..3) the fault concerns (default 1)");
  sim->add_option("--fault-at", o->fault_at, "when the fault is injected [s] (default 1.0)");
  add_plant_options(sim, o->plant);
  sim->add_option("--targets", o->targets,
                  "replay a target stream instead of a motion (CSV: t_send,x,y,z,t_arrive,vx,vy,vz on the motion "
                  "clock, '#' comments): the robot waits at the ready point and flies each target as it comes");
  sim->add_option("--ready", o->ready, "with --targets: the ready point X,Y,Z [m] (default 0,0,0.75)");
  sim->add_option("--robot", o->robot, "robot file (reference-robot.toml format)");
  sim->add_option("--model-robot", o->model_robot,
                  "the controller's own robot file (its feed-forward; e.g. identified): the robot's but for its "
                  "masses and inertias and the drives' K_I; the plant keeps --robot (times --plant-mass-scale)");
  sim->add_option("--log", o->log, "write every tick to this CSV file");
  sim->add_option("--plots", o->plots, "draw PNG figures into this folder");
  sim->add_option("--json", o->json, "write the summary (a list with --compare) as JSON");
  sim->add_flag("--compare", o->compare,
                "run plain PD and eq. (11) with each model, literal and with velocity feed-forward");
  sim->add_flag("--fault-matrix", o->fault_matrix,
                "every fault kind x every drive x every phase (bring-up, approach, peak speed, peak torque, during a "
                "stop), over CAN: a table, and with --json a list of cells");
  sim->footer(
      "Exit status: 0 the motion was flown to its end (--compare: every run; --fault-matrix: no cell uncontrolled),\n"
      "1 a run-time failure (an output could not be written), 2 bad input (nothing moved), 3 a controlled stop\n"
      "before the end, 4 an uncontrolled stop (a workspace or joint limit touched, a drive left enabled, the robot\n"
      "still moving; --fault-matrix: some cell).\n"
      "Outputs: a run that stops (3, 4) writes its outputs, which say how it stopped. A refused run (2) writes\n"
      "none and removes the files it would have written (--json, --log, and run.csv, compare.json and the\n"
      "figures in --plots), so that no previous run's results are left looking like its own. JSON files are\n"
      "written whole or not at all (a temporary file renamed).");
  commands.push_back({sim, [o] { return run_sim(*o); }});
}

}  // namespace robotenis::tools
