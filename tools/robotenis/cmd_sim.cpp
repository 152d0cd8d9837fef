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
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "config/motion_file.hpp"
#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "host_sim/simulation.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "tools/cli/cli_common.hpp"
#include "tools/cli/cli_main.hpp"
#include "tools/cli/plant_cli.hpp"

namespace robotenis::tools {
namespace {

using Json = nlohmann::ordered_json;

struct SimCliOptions {
  std::string motion, robot, control = "ffpd-vel", model = "full", log, plots, json, bus = "direct";
  std::string vmax = "4", amax = "98.1";
  PlantOptionText plant;
  std::string kp, kd, lead;
  std::string fault, fault_axis = "1", fault_at = "1.0";
  bool compare = false;
};

constexpr double kMaxLeadPeriods = 10.0;
constexpr double kEarliestFaultS = 0.1;  // the drives are up by then

/// The summary as a JSON object (the keys of the summary file: max_position_error_mm, ...).
Json summary_json(const host_sim::SimSummary& s) {
  Json j{{"control", s.control},
         {"model", s.model},
         {"completed", s.completed},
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
  return j;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void print_summary(const host_sim::SimSummary& s) {
  std::printf("RoboTenis simulation: control %s, model %s, %s\n", s.control.c_str(), s.model.c_str(),
              s.completed ? "motion completed" : ("STOPPED: " + s.stop_reason).c_str());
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
  if (!s.completed)
    std::printf("  drives %s at the end\n", s.drives_disabled_at_end ? "all disabled" : "STILL ENABLED");
}

Result<void> check_plot_dir(const std::string& dir) {
  if (dir.empty()) return {};
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    return make_error(Status::kIoError, "--plots: cannot create '%s': %s", dir.c_str(), std::strerror(errno));
  }
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || ::access(dir.c_str(), W_OK) != 0) {
    return make_error(Status::kIoError, "--plots: '%s' is not a writable folder", dir.c_str());
  }
  return {};
}

Result<void> run_plotter(const std::vector<std::string>& args) {
  std::string cmd = "/usr/bin/python3 " + shell_quote(std::string(ROBOTENIS_SOURCE_DIR) + "/tools/plot_run.py");
  for (const std::string& a : args) cmd += " " + shell_quote(a);
  cmd += " >/dev/null";
  if (std::system(cmd.c_str()) != 0) return make_error(Status::kIoError, "plotting failed (%s)", cmd.c_str());
  return {};
}

Result<void> write_json(const std::string& path, const Json& j) {
  std::ofstream f(path);
  f << j.dump(2) << "\n";
  if (!f) return make_error(Status::kIoError, "cannot write '%s'", path.c_str());
  return {};
}

/// --fault, --fault-axis, --fault-at (only with --bus can, within the motion).
Result<host_sim::BusFault> parse_fault(const SimCliOptions& o, host_sim::SimBus bus, const Motion& motion) {
  host_sim::BusFault f;
  if (o.fault.empty()) return f;
  if (bus != host_sim::SimBus::kCan) return make_error(Status::kInvalidArgument, "--fault needs --bus can");
  const Result<host_sim::BusFault::Kind> kind = host_sim::parse_bus_fault(o.fault);
  if (!kind.ok()) return with_context(kind.error(), "--fault");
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

/// The controller's configuration from the options: law, model, gains, lead.
Result<ControllerConfig> controller_config(const SimCliOptions& o, const RobotParams& params) {
  ControllerConfig c;
  ROBOTENIS_ASSIGN_OR_RETURN(c.gains.form, config::parse_control(o.control));
  ROBOTENIS_ASSIGN_OR_RETURN(c.model, config::parse_model(o.model));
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

Result<SimSetup> setup(const SimCliOptions& o, Motion& motion) {
  SimSetup s;
  ROBOTENIS_ASSIGN_OR_RETURN(s.params, config::load_robot(o.robot));
  ROBOTENIS_TRY(config::load_valid_motion(o.motion, o.vmax, o.amax, DeltaKinematics(s.params), motion));
  ROBOTENIS_ASSIGN_OR_RETURN(s.options.controller, controller_config(o, s.params));
  if (o.bus == "can") {
    s.options.bus = host_sim::SimBus::kCan;
  } else if (o.bus != "direct") {
    return make_error(Status::kInvalidArgument, "--bus: '%s' is not one of direct, can", o.bus.c_str());
  }
  ROBOTENIS_ASSIGN_OR_RETURN(s.options.fault, parse_fault(o, s.options.bus, motion));
  ROBOTENIS_ASSIGN_OR_RETURN(s.options.plant, parse_plant_options(o.plant));
  if (o.compare && !o.log.empty()) {
    return make_error(Status::kInvalidArgument, "--log goes with a single run, not with --compare");
  }
  ROBOTENIS_TRY(check_output_file(o.log, "--log"));
  ROBOTENIS_TRY(check_output_file(o.json, "--json"));
  ROBOTENIS_TRY(check_plot_dir(o.plots));
  return s;
}

Result<int> run_compare(const SimCliOptions& o, const SimSetup& setup, const Motion& motion) {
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
  std::printf("%-9s %-10s %14s %14s %18s %10s\n", "control", "model", "max err [mm]", "rms err [mm]",
              "peak torque [N m]", "completed");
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
    std::printf("%-9s %-10s %14.3f %14.3f %18.2f %10s\n", s.control.c_str(), s.model.c_str(), s.max_position_error_mm,
                s.rms_position_error_mm, peak, s.completed ? "yes" : s.stop_reason.c_str());
    runs.push_back(summary_json(s));
  }
  const std::string json_path = !o.json.empty() ? o.json : (o.plots.empty() ? "" : o.plots + "/compare.json");
  if (!json_path.empty()) ROBOTENIS_TRY(write_json(json_path, runs));
  if (!o.plots.empty()) {
    ROBOTENIS_TRY(run_plotter({"--compare", json_path, o.plots}));
    std::printf("plots: %s/comparison.png\n", o.plots.c_str());
  }
  return 0;
}

Result<int> run_single(const SimCliOptions& o, const SimSetup& setup, const Motion& motion) {
  std::vector<host_sim::LogRow> log;
  const bool want_log = !o.log.empty() || !o.plots.empty();
  host_sim::SimSummary s;
  const Result<void> r = host_sim::run_simulation(setup.params, motion, setup.options, s, want_log ? &log : nullptr);
  if (!r.ok()) return with_context(r.error(), "simulation refused");
  print_summary(s);
  if (!o.json.empty()) ROBOTENIS_TRY(write_json(o.json, summary_json(s)));
  std::string log_path = o.log;
  if (!o.plots.empty() && log_path.empty()) log_path = o.plots + "/run.csv";
  if (!log_path.empty()) ROBOTENIS_TRY(host_sim::write_log_csv(log_path, log));
  if (!o.log.empty()) std::printf("log: %s\n", o.log.c_str());
  if (!o.plots.empty()) {
    ROBOTENIS_TRY(run_plotter({log_path, o.plots}));
    std::printf("plots: %s/position.png, position_error.png, speed.png, torques.png\n", o.plots.c_str());
  }
  if (!s.completed) return make_error(Status::kFault, "the motion was not completed: %s", s.stop_reason.c_str());
  return 0;
}

Result<int> run_sim(const SimCliOptions& o) {
  static Motion motion;  // large fixed-capacity object: keep it off the stack
  ROBOTENIS_ASSIGN_OR_RETURN(SimSetup s, setup(o, motion));
  static const platform::MonotonicClock wall_clock;  // task timings and the real-time factor
  s.options.wall_clock = &wall_clock;
  return o.compare ? run_compare(o, s, motion) : run_single(o, s, motion);
}

}  // namespace

void add_sim_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<SimCliOptions>();
  CLI::App* sim =
      app.add_subcommand("sim", "Fly a motion (default: the table-tennis motion) against the simulated robot");
  sim->add_option("--motion", o->motion, "motion file (default: the built-in 20-segment table-tennis motion)");
  sim->add_option("--vmax", o->vmax, "peak speed of every segment [m/s] (default 4)");
  sim->add_option("--amax", o->amax, "peak acceleration of every segment [m/s^2] (default 98.1)");
  sim->add_option("--control", o->control,
                  "control law: ffpd (seed eq. 11), ffpd-vel (eq. 11 + desired velocity, default), pd-vel, pd (plain)");
  sim->add_option("--model", o->model, "feed-forward model: full (default), lumped, massless");
  sim->add_option("--kp", o->kp, "position gain Kp [1/s]");
  sim->add_option("--kd", o->kd, "velocity-error gain Kd [-]");
  sim->add_option("--lead", o->lead,
                  "feed-forward lead [s] (default 1.5 control periods: one tick of bus delay + half a tick)");
  sim->add_option("--bus", o->bus,
                  "drive bus: direct (in-process drives, default) or can (CiA 402 over an in-memory CAN bus)");
  sim->add_option("--fault", o->fault, "with --bus can: inject heartbeat, tpdo, emcy, bus-off or corrupt-tpdo");
  sim->add_option("--fault-axis", o->fault_axis, "the drive (1..3) the fault concerns (default 1)");
  sim->add_option("--fault-at", o->fault_at, "when the fault is injected [s] (default 1.0)");
  add_plant_options(sim, o->plant);
  sim->add_option("--robot", o->robot, "robot file (reference-robot.toml format)");
  sim->add_option("--log", o->log, "write every tick to this CSV file");
  sim->add_option("--plots", o->plots, "draw PNG figures into this folder");
  sim->add_option("--json", o->json, "write the summary (a list with --compare) as JSON");
  sim->add_flag("--compare", o->compare,
                "run plain PD and eq. (11) with each model, literal and with velocity feed-forward");
  commands.push_back({sim, [o] { return run_sim(*o); }});
}

}  // namespace robotenis::tools
