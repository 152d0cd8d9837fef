// robotenis identify --log RUN.csv [--robot FILE] [--torque drive|velocity] [--friction] [--drive-integral]
//                    [--window-ms W] [--robot-out FILE.toml] [--json F]
// robotenis identify --excite --motion-out FILE.csv [--robot FILE] [--margin M]
//
// The robot's masses and inertias from a logged run (tools/identify/identify.hpp):
// least squares on the inverse dynamics' regressor, with the standard errors
// and the condition number. --excite writes a motion whose torques excite
// every parameter. Exit status: 0 identified (or the motion written), 2 bad
// input (a missing column, a motion that excites too little: the message says which).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "outputs.hpp"
#include "tools/cli/cli_common.hpp"
#include "tools/identify/identify.hpp"

namespace robotenis::tools {
namespace {

struct IdentifyCliOptions {
  std::string log, robot, torque = "velocity", window_ms = "8", degree = "5", delay = "1", robot_out, json, motion_out,
                          margin = "0.1";
  bool friction = false, excite = false, drive_integral = false, gear_stiffness = false;
};

Result<int> write_excitation(const IdentifyCliOptions& o, const RobotParams& robot) {
  if (o.motion_out.empty()) return make_error(Status::kInvalidArgument, "--excite needs --motion-out FILE.csv");
  ROBOTENIS_TRY(check_output_file(o.motion_out, "--motion-out"));
  ROBOTENIS_ASSIGN_OR_RETURN(const double margin, config::parse_in_range(o.margin, "--margin", 0.0, 0.45));
  const std::vector<Vec3> w = excitation_waypoints(robot, margin);
  std::ofstream f(o.motion_out);
  f << "# An excitation motion for robotenis identify: " << w.size() << " waypoints inside the workspace\n"
    << "# shrunk by " << margin << " of its size on every side. Fly it, e.g.\n"
    << "#   robotenis sim --motion FILE --time-scale auto --log RUN.csv\n"
    << "# then identify from the log: robotenis identify --log RUN.csv --robot-out ROBOT.toml\nx,y,z\n";
  char line[96];
  for (const Vec3& p : w) {
    (void)std::snprintf(line, sizeof line, "%.4f,%.4f,%.4f\n", p.x(), p.y(), p.z());
    f << line;
  }
  f.close();
  if (!f) return make_error(Status::kIoError, "cannot write '%s'", o.motion_out.c_str());
  std::printf("excitation motion: %zu waypoints -> %s\n", w.size(), o.motion_out.c_str());
  return 0;
}

Result<int> run_identify(const IdentifyCliOptions& o) {
  ROBOTENIS_ASSIGN_OR_RETURN(const RobotParams robot, config::load_robot(o.robot));
  if (o.excite) return write_excitation(o, robot);
  if (o.log.empty()) return make_error(Status::kInvalidArgument, "give --log RUN.csv (or --excite)");
  ROBOTENIS_TRY(check_output_file(o.json, "--json"));
  ROBOTENIS_TRY(check_output_file(o.robot_out, "--robot-out"));
  IdentifyOptions opt;
  opt.friction = o.friction;
  opt.drive_integral = o.drive_integral;
  opt.gear_stiffness = o.gear_stiffness;
  if (o.torque == "drive") {
    opt.torque = TorqueSource::kDrive;
  } else if (o.torque != "velocity") {
    return make_error(Status::kInvalidArgument, "--torque: '%s' is not one of drive, velocity", o.torque.c_str());
  }
  ROBOTENIS_ASSIGN_OR_RETURN(const IdentifyLog log, read_identify_log(o.log));
  constexpr double kMaxWindowMs = 200.0;
  ROBOTENIS_ASSIGN_OR_RETURN(const double window_ms,
                             config::parse_in_range(o.window_ms, "--window-ms", 1.0, kMaxWindowMs));
  opt.half_window = static_cast<int>(std::lround(window_ms * 1e-3 / log.period_s));
  ROBOTENIS_ASSIGN_OR_RETURN(const double degree, config::parse_in_range(o.degree, "--degree", 2.0, 7.0));
  ROBOTENIS_ASSIGN_OR_RETURN(const double delay, config::parse_in_range(o.delay, "--command-delay", 0.0, 100.0));
  if (degree != std::floor(degree) || delay != std::floor(delay)) {
    return make_error(Status::kInvalidArgument, "--degree and --command-delay are whole numbers");
  }
  opt.degree = static_cast<int>(degree);
  opt.command_delay_rows = static_cast<int>(delay);
  ROBOTENIS_ASSIGN_OR_RETURN(const Identification id, identify(robot, log, opt));

  std::printf("identified from %s: %zu rows, condition number %.1f\n", o.log.c_str(), id.samples, id.condition_number);
  std::printf("  %-32s %14s %12s %12s\n", "parameter", "value", "std error", "was");
  const double was[4] = {robot.inertia.arm_motor_inertia_kgm2, robot.inertia.arm_mass_kg, robot.inertia.forearm_mass_kg,
                         robot.inertia.platform_mass_kg};
  for (std::size_t k = 0; k < id.params.size(); ++k) {
    const IdentifiedParam& p = id.params[k];
    if (k < 4) {
      std::printf("  %-32s %14.6g %12.3g %12.6g\n", p.name.c_str(), p.value, p.std_error, was[k]);
    } else {
      std::printf("  %-32s %14.6g %12.3g %12s\n", p.name.c_str(), p.value, p.std_error, "-");
    }
  }
  std::printf("  rms residual %.4f / %.4f / %.4f N m of rms torques %.2f / %.2f / %.2f N m\n", id.rms_residual_Nm[0],
              id.rms_residual_Nm[1], id.rms_residual_Nm[2], id.rms_torque_Nm[0], id.rms_torque_Nm[1],
              id.rms_torque_Nm[2]);
  if (!o.robot_out.empty()) {
    const std::string header = "The robot " + (o.robot.empty() ? std::string("(reference)") : o.robot) +
                               " with its masses and inertias identified from " + o.log +
                               "\nby robotenis identify (condition number " + std::to_string(id.condition_number) +
                               ").";
    ROBOTENIS_TRY(config::write_robot_file(o.robot_out, id.robot, header));
    std::printf("  robot file -> %s (robotenis sim --model-robot %s)\n", o.robot_out.c_str(), o.robot_out.c_str());
  }
  if (!o.json.empty()) {
    Json params = Json::object();
    for (const IdentifiedParam& p : id.params) params[p.name] = {{"value", p.value}, {"std_error", p.std_error}};
    const Json j{{"log", o.log},
                 {"samples", id.samples},
                 {"condition_number", id.condition_number},
                 {"parameters", params},
                 {"rms_residual_Nm", id.rms_residual_Nm},
                 {"rms_torque_Nm", id.rms_torque_Nm}};
    ROBOTENIS_TRY(write_json(o.json, j));
  }
  return 0;
}

}  // namespace

void add_identify_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<IdentifyCliOptions>();
  CLI::App* c = app.add_subcommand(
      "identify", "The robot's masses and inertias from a logged run (least squares on the dynamics' regressor)");
  c->add_option("--log", o->log, "the run's log (robotenis sim --log: t, state, alpha1..3, torque1..3 / vel_ref1..3)");
  c->add_option("--robot", o->robot, "the robot whose masses are identified (its geometry and drives are known)");
  c->add_option("--torque", o->torque,
                "velocity (default: each tick's mean torque from the velocity references and K_V) or drive (the "
                "drives' torque samples)");
  c->add_option("--command-delay", o->delay,
                "with --torque velocity: ticks from a reference's row to the tick it drives (default 1: latched at "
                "the next SYNC)");
  c->add_option("--degree", o->degree, "the smoothing polynomial's degree (default 5)");
  c->add_flag("--friction", o->friction, "also the joints' viscous and Coulomb friction");
  c->add_flag(
      "--drive-integral", o->drive_integral,
      "also the drives' K_I (PI velocity loops), written to the robot file's velocity_integral_gain_Nm_per_rad");
  c->add_flag("--gear-stiffness", o->gear_stiffness,
              "also the gears' stiffness (searched, 1e3..1e7 N m/rad or rigid), written to the robot file's "
              "gear_stiffness_Nm_per_rad");
  c->add_option("--window-ms", o->window_ms, "half the zero-phase smoothing window [ms] (default 8)");
  c->add_option("--robot-out", o->robot_out, "write the robot file with the identified values");
  c->add_option("--json", o->json, "write {parameters: {name: {value, std_error}}, condition_number, ...}");
  c->add_flag("--excite", o->excite, "write an excitation motion instead (--motion-out)");
  c->add_option("--motion-out", o->motion_out, "with --excite: the motion file to write");
  c->add_option("--margin", o->margin, "with --excite: keep this share of the workspace free at each side (0.1)");
  commands.push_back({c, [o] { return run_identify(*o); }});
}

}  // namespace robotenis::tools
