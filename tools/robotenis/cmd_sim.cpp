// robotenis sim: the controller flying a motion against the software plant.
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"
#include "host_sim/simulation.hpp"
#include "motion_file.hpp"
#include "plant_cli.hpp"

namespace robotenis::tools {
namespace {

struct SimCliOptions {
  std::string motion, robot, control = "ffpd-vel", model = "full", log, plots, json, bus = "direct";
  std::string vmax = "4", amax = "98.1";
  PlantOptionText plant;
  std::string kp, kd, lead;
  std::string fault, fault_axis = "1", fault_at = "1.0";
  bool compare = false;
};

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

double parse_nonnegative(const std::string& text, const std::string& what) {
  const double v = parse_number(text, what);
  if (v < 0.0) throw CliError(what + ": must be >= 0, got " + text);
  return v;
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
    std::printf("  CAN bus: load %.1f %% of 1 Mbit/s per 1 ms cycle (busiest cycle %.1f %%)\n"
                "           %llu frames sent, %llu received, %llu malformed, %llu missed TPDOs, %llu SDO transfers\n",
                s.bus_load_percent, s.bus_load_max_percent, static_cast<unsigned long long>(s.bus_frames_sent),
                static_cast<unsigned long long>(s.bus_frames_received), static_cast<unsigned long long>(s.bus_malformed),
                static_cast<unsigned long long>(s.bus_missed_tpdo), static_cast<unsigned long long>(s.bus_sdo_transfers));
  }
  if (!s.completed) std::printf("  drives %s at the end\n", s.drives_disabled_at_end ? "all disabled" : "STILL ENABLED");
}

void check_plot_dir(const std::string& dir) {
  if (dir.empty()) return;
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    throw CliError("--plots: cannot create '" + dir + "': " + std::strerror(errno));
  }
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || ::access(dir.c_str(), W_OK) != 0) {
    throw CliError("--plots: '" + dir + "' is not a writable folder");
  }
}

void run_plotter(const std::vector<std::string>& args) {
  std::string cmd = "/usr/bin/python3 " + shell_quote(std::string(ROBOTENIS_SOURCE_DIR) + "/tools/plot_run.py");
  for (const std::string& a : args) cmd += " " + shell_quote(a);
  cmd += " >/dev/null";
  if (std::system(cmd.c_str()) != 0) throw CliError("plotting failed (" + cmd + ")");
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text << "\n";
  if (!f) throw CliError("cannot write '" + path + "'");
}

}  // namespace

void add_sim_command(CLI::App& app) {
  auto o = std::make_shared<SimCliOptions>();
  CLI::App* sim = app.add_subcommand("sim", "Fly a motion (default: the table-tennis motion) against the simulated robot");
  sim->add_option("--motion", o->motion, "motion file (default: the built-in 20-segment table-tennis motion)");
  sim->add_option("--vmax", o->vmax, "peak speed of every segment [m/s] (default 4)");
  sim->add_option("--amax", o->amax, "peak acceleration of every segment [m/s^2] (default 98.1)");
  sim->add_option("--control", o->control,
                  "control law: ffpd (seed eq. 11), ffpd-vel (eq. 11 + desired velocity, default), pd-vel, pd (plain)");
  sim->add_option("--model", o->model, "feed-forward model: full (default), lumped, massless");
  sim->add_option("--kp", o->kp, "position gain Kp [1/s]");
  sim->add_option("--kd", o->kd, "velocity-error gain Kd [-]");
  sim->add_option("--lead", o->lead, "feed-forward lead [s] (default 1.5 control periods: one tick of bus delay + half a tick)");
  sim->add_option("--bus", o->bus, "drive bus: direct (in-process drives, default) or can (CiA 402 over an in-memory CAN bus)");
  sim->add_option("--fault", o->fault, "with --bus can: inject heartbeat, tpdo, emcy, bus-off or corrupt-tpdo");
  sim->add_option("--fault-axis", o->fault_axis, "the drive (1..3) the fault concerns (default 1)");
  sim->add_option("--fault-at", o->fault_at, "when the fault is injected [s] (default 1.0)");
  add_plant_options(sim, o->plant);
  sim->add_option("--robot", o->robot, "robot file (reference-robot.toml format)");
  sim->add_option("--log", o->log, "write every tick to this CSV file");
  sim->add_option("--plots", o->plots, "draw PNG figures into this folder");
  sim->add_option("--json", o->json, "write the summary (a list with --compare) as JSON");
  sim->add_flag("--compare", o->compare, "run plain PD and eq. (11) with each model, literal and with velocity feed-forward");
  sim->callback([o] {
    const RobotParams params = load_robot(o->robot);
    const DeltaKinematics kin(params);
    std::vector<Vec3> waypoints;
    std::string error;
    if (o->motion.empty()) {
      if (!parse_motion_text(builtin_tabletennis_motion_text(), "built-in table-tennis motion", waypoints, error)) {
        throw CliError(error);
      }
    } else if (!load_motion_file(o->motion, waypoints, error)) {
      throw CliError(error);
    }
    static Motion motion;
    build_valid_motion(waypoints, parse_positive(o->vmax, "--vmax"), parse_positive(o->amax, "--amax"), kin, motion);

    host_sim::SimOptions base;
    if (parse_control_form(o->control.c_str(), base.controller.gains.form) != Status::kOk) {
      throw CliError("--control: '" + o->control + "' is not one of ffpd, ffpd-vel, pd-vel, pd");
    }
    base.controller.model = parse_model(o->model);
    if (!o->kp.empty()) base.controller.gains.kp_per_s = parse_nonnegative(o->kp, "--kp");
    if (!o->kd.empty()) base.controller.gains.kd = parse_nonnegative(o->kd, "--kd");
    if (!o->lead.empty()) {
      base.controller.feedforward_lead_periods =
          parse_in_range(o->lead, "--lead", 0.0, 10.0 * params.control_period_s) / params.control_period_s;
    }
    if (o->bus == "can") {
      base.bus = host_sim::SimBus::kCan;
    } else if (o->bus != "direct") {
      throw CliError("--bus: '" + o->bus + "' is not one of direct, can");
    }
    if (!o->fault.empty()) {
      if (base.bus != host_sim::SimBus::kCan) throw CliError("--fault needs --bus can");
      if (!host_sim::parse_bus_fault(o->fault, base.fault.kind)) {
        throw CliError("--fault: '" + o->fault + "' is not one of heartbeat, tpdo, emcy, bus-off, corrupt-tpdo");
      }
      const double axis = parse_number(o->fault_axis, "--fault-axis");
      if (axis != 1.0 && axis != 2.0 && axis != 3.0) throw CliError("--fault-axis: must be 1, 2 or 3, got " + o->fault_axis);
      base.fault.axis = static_cast<int>(axis);
      base.fault.at_s = parse_nonnegative(o->fault_at, "--fault-at");
      if (base.fault.at_s < 0.1) {
        throw CliError("--fault-at: " + o->fault_at + " s is before the drives are up (give at least 0.1 s)");
      }
      if (base.fault.at_s > motion.duration_s()) {
        throw CliError("--fault-at: " + o->fault_at + " s is after the end of the motion (" +
                       std::to_string(motion.duration_s()) + " s)");
      }
    }
    parse_plant_options(o->plant, base.plant);

    if (o->compare && !o->log.empty()) throw CliError("--log goes with a single run, not with --compare");
    check_output_file(o->log, "--log");
    check_output_file(o->json, "--json");
    check_plot_dir(o->plots);

    if (o->compare) {
      struct Case { ControlForm form; DynamicsModel model; };
      const Case cases[] = {
          {ControlForm::kPd, DynamicsModel::kFull},          {ControlForm::kPdVel, DynamicsModel::kFull},
          {ControlForm::kFfpd, DynamicsModel::kMassless},
          {ControlForm::kFfpd, DynamicsModel::kLumped},      {ControlForm::kFfpd, DynamicsModel::kFull},
          {ControlForm::kFfpdVel, DynamicsModel::kMassless}, {ControlForm::kFfpdVel, DynamicsModel::kLumped},
          {ControlForm::kFfpdVel, DynamicsModel::kFull},
      };
      std::string json = "[";
      std::printf("%-9s %-10s %14s %14s %18s %10s\n", "control", "model", "max err [mm]", "rms err [mm]",
                  "peak torque [N m]", "completed");
      for (const Case& c : cases) {
        host_sim::SimOptions opt = base;
        opt.controller.gains.form = c.form;
        opt.controller.model = c.model;
        opt.record_log = false;
        host_sim::SimSummary s;
        const Error e = host_sim::run_simulation(params, motion, opt, s, nullptr);
        if (e.code != Status::kOk) throw CliError("simulation refused: " + describe(e));
        if (c.form == ControlForm::kPd || c.form == ControlForm::kPdVel) s.model = "none";
        const double peak = std::max({s.peak_torque_Nm[0], s.peak_torque_Nm[1], s.peak_torque_Nm[2]});
        std::printf("%-9s %-10s %14.3f %14.3f %18.2f %10s\n", s.control.c_str(), s.model.c_str(),
                    s.max_position_error_mm, s.rms_position_error_mm, peak, s.completed ? "yes" : s.stop_reason.c_str());
        json += (json.size() > 1 ? ",\n " : "") + host_sim::summary_json(s);
      }
      const std::string json_path = !o->json.empty() ? o->json : (o->plots.empty() ? "" : o->plots + "/compare.json");
      if (!json_path.empty()) write_text(json_path, json + "]");
      if (!o->plots.empty()) {
        run_plotter({"--compare", json_path, o->plots});
        std::printf("plots: %s/comparison.png\n", o->plots.c_str());
      }
      return;
    }

    std::vector<host_sim::LogRow> log;
    const bool want_log = !o->log.empty() || !o->plots.empty();
    host_sim::SimSummary s;
    const Error e = host_sim::run_simulation(params, motion, base, s, want_log ? &log : nullptr);
    if (e.code != Status::kOk) throw CliError("simulation refused: " + describe(e));
    print_summary(s);
    if (!o->json.empty()) write_text(o->json, host_sim::summary_json(s));
    std::string log_path = o->log;
    if (!o->plots.empty() && log_path.empty()) log_path = o->plots + "/run.csv";
    if (!log_path.empty() && !host_sim::write_log_csv(log_path, log)) throw CliError("cannot write '" + log_path + "'");
    if (!o->log.empty()) std::printf("log: %s\n", o->log.c_str());
    if (!o->plots.empty()) {
      run_plotter({log_path, o->plots});
      std::printf("plots: %s/position.png, position_error.png, speed.png, torques.png\n", o->plots.c_str());
    }
    if (!s.completed) throw CliError("the motion was not completed: " + s.stop_reason);
  });
}

}  // namespace robotenis::tools
