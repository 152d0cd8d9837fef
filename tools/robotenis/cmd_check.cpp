// robotenis check: what the robot would make of a motion, without flying it.
// Per segment: duration, peak speed, peak acceleration, peak torque of each
// drive (with the bound between samples) and the verdict; then the motion's
// verdict, the same check robotenis sim and robotenis-fw make before they
// enable the drives. Exit 0 when the motion would be accepted, 2 when not.
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "config/motion_request.hpp"
#include "config/robot_file.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "planning/feasibility.hpp"
#include "tools/cli/cli_common.hpp"
#include "tools/cli/cli_main.hpp"

namespace robotenis::tools {
namespace {

constexpr double kG = 9.80665;

struct CheckOptions {
  config::MotionRequest motion;
  std::string robot, json;
};

void print_table(const config::MotionStore& s, const SegmentFeasibility* seg, double margin, const DriveParams& d) {
  std::printf("segment  duration [s]  speed [m/s]  accel [g]   torque 1    torque 2    torque 3 [N m]  verdict\n");
  for (int i = 0; i < s.path->segment_count(); ++i) {
    const SegmentFeasibility& f = seg[i];
    const double k = s.scaling.factor[static_cast<std::size_t>(i)];
    std::printf("%7d  %12.4f  %11.3f  %9.2f  %10.1f  %10.1f  %10.1f      %s%s\n", i + 1, f.duration_s, f.peak_speed_m_s,
                f.peak_accel_m_s2 / kG, f.peak_torque_Nm[0], f.peak_torque_Nm[1], f.peak_torque_Nm[2],
                f.feasible ? "ok" : "TOO MUCH",
                k > 1.0 ? (" (slowed x" + std::to_string(k).substr(0, 5) + ")").c_str() : "");
  }
  std::printf("allowed: %.1f N m (%.2f x %.0f N m) and %.1f rad/s at each drive\n", margin * d.torque_limit_Nm, margin,
              d.torque_limit_Nm, d.velocity_limit_rad_s);
}

Result<void> write_json(const std::string& path, const config::MotionStore& s, const SegmentFeasibility* seg,
                        const Result<void>& verdict, const std::string& message) {
  if (path.empty()) return {};
  nlohmann::ordered_json segments = nlohmann::ordered_json::array();
  for (int i = 0; i < s.path->segment_count(); ++i) {
    const SegmentFeasibility& f = seg[i];
    segments.push_back({{"segment", i + 1},
                        {"duration_s", f.duration_s},
                        {"peak_speed_mps", f.peak_speed_m_s},
                        {"peak_accel_g", f.peak_accel_m_s2 / kG},
                        {"peak_torque_Nm", f.peak_torque_Nm},
                        {"peak_rate_rad_s", f.peak_rate_rad_s},
                        {"time_scale", s.scaling.factor[static_cast<std::size_t>(i)]},
                        {"feasible", f.feasible}});
  }
  const nlohmann::ordered_json j{
      {"accepted", verdict.ok()}, {"reason", message}, {"duration_s", s.path->duration_s()}, {"segments", segments}};
  std::ofstream f(path);
  f << j.dump(2) << "\n";
  if (!f) return make_error(Status::kIoError, "--json: cannot write '%s'", path.c_str());
  return {};
}

Result<int> run_check(const CheckOptions& o) {
  ROBOTENIS_TRY(check_output_file(o.json, "--json"));
  ROBOTENIS_ASSIGN_OR_RETURN(const RobotParams params, config::load_robot(o.robot));
  auto store = std::make_unique<config::MotionStore>();
  ROBOTENIS_TRY(config::prepare_motion(o.motion, params, *store));
  const double margin = std::stod(o.motion.torque_margin);  // parsed and checked by prepare_motion
  FeasibilityOptions fo;
  fo.torque_margin = margin;
  fo.sample_period_s = params.control_period_s;
  auto seg = std::make_unique<std::array<SegmentFeasibility, Motion::kMaxSegments>>();
  const DeltaKinematics kin(params);
  const Result<FeasibilityViolation> figures = check_feasibility(
      *store->path, kin, InverseDynamics(params, DynamicsModel::kFull), fo, seg->data(), Motion::kMaxSegments);
  if (!figures.ok()) return with_context(figures.error(), "motion rejected");
  std::printf("robotenis check: %s, %d segments, %s, %.3f s\n",
              o.motion.file.empty() ? "built-in table-tennis motion" : o.motion.file.c_str(),
              store->path->segment_count(), o.motion.pass_through ? "pass-through" : "rest to rest",
              store->path->duration_s());
  print_table(*store, seg->data(), margin, params.drive);
  const std::string scaling = config::describe_scaling(*store);
  if (!scaling.empty()) std::printf("%s\n", scaling.c_str());
  const Result<void> verdict = config::check_motion(o.motion, params, *store);
  char line[512] = "";
  if (!verdict.ok()) (void)format_error(verdict.error(), "segment", line, sizeof line);
  std::printf("verdict: %s\n", verdict.ok() ? "accepted" : line);
  ROBOTENIS_TRY(write_json(o.json, *store, seg->data(), verdict, line));
  return verdict.ok() ? 0 : kExitBadInput;
}

}  // namespace

void add_check_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<CheckOptions>();
  CLI::App* sub = app.add_subcommand("check", "What the robot would make of a motion, per segment, without flying it");
  sub->add_option("--motion", o->motion.file, "motion file (default: the built-in table-tennis motion)");
  sub->add_flag("--pass-through", o->motion.pass_through, "through the interior waypoints without stopping");
  sub->add_option("--vmax", o->motion.vmax, "speed limit [m/s] (default 4)");
  sub->add_option("--amax", o->motion.amax, "acceleration limit [m/s^2] (default 98.1)");
  sub->add_option("--torque-margin", o->motion.torque_margin,
                  "share of the drives' torque limit a motion may need (default 0.9)");
  sub->add_option("--time-scale", o->motion.time_scale, "off (default: refuse what the drives cannot fly) or auto");
  sub->add_option("--robot", o->robot, "robot file (reference-robot.toml format)");
  sub->add_option("--json", o->json, "write the per-segment figures and the verdict as JSON");
  commands.push_back({sub, [o] { return run_check(*o); }});
}

}  // namespace robotenis::tools
