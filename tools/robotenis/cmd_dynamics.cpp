// robotenis dynamics: the inverse dynamics of a motion, one CSV row every 1 ms.
// robotenis models:   the paper's model comparison (full vs lumped vs massless).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "config/motion_file.hpp"
#include "config/motion_request.hpp"
#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"
#include "tools/cli/cli_main.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis::tools {
namespace {

struct MotionOptions {
  std::string from, to, motion, robot, vmax, amax, model = "full";
  bool pass_through = false;
};

void add_motion_options(CLI::App* sub, MotionOptions& o) {
  sub->add_option("--from", o.from, "start point X,Y,Z [m]");
  sub->add_option("--to", o.to, "end point X,Y,Z [m]");
  sub->add_option("--motion", o.motion, "motion file (CSV: header x,y,z, one waypoint a line)");
  sub->add_option("--vmax", o.vmax, "peak speed of every segment [m/s]")->required();
  sub->add_option("--amax", o.amax, "peak acceleration of every segment [m/s^2]")->required();
  sub->add_option("--robot", o.robot, "robot file (reference-robot.toml format)");
  sub->add_flag("--pass-through", o.pass_through, "through the interior waypoints without stopping");
}

struct TorqueRow {
  double t;
  Vec3 p, alpha, tau;
};

/// The motion's torques at every control period and exactly at its end.
Result<std::vector<TorqueRow>> torque_profile(const MotionPath& motion, const DeltaKinematics& kin,
                                              const InverseDynamics& dyn, double period_s) {
  std::vector<TorqueRow> rows;
  const double duration = motion.duration_s();
  const auto steps = static_cast<long>(std::floor(duration / period_s + 1e-9));
  rows.reserve(static_cast<std::size_t>(steps) + 2);
  for (long k = 0; k <= steps + 1; ++k) {
    double t = static_cast<double>(k) * period_s;
    if (t > duration - 1e-12) t = duration;
    const CartesianSample s = motion.eval(t, -1);
    const Result<JointMotion> j = kin.inverse_motion(s.p_m, s.v_m_s, s.a_m_s2);
    if (!j.ok()) return with_context(j.error(), "inverse kinematics failed at t = %g", t);
    const Result<DynamicsResult> d = dyn.compute(kin.pose_terms(s.p_m, j->alpha_rad), *j, s.v_m_s, s.a_m_s2);
    if (!d.ok()) return with_context(d.error(), "inverse dynamics failed at t = %g", t);
    rows.push_back({t, s.p_m, j->alpha_rad, d->tau_Nm});
    if (t == duration) break;
  }
  return rows;
}

/// Waypoints from --motion FILE, or from --from/--to; an error if neither or both.
Result<std::vector<Vec3>> waypoints_from_options(const MotionOptions& o) {
  const bool have_file = !o.motion.empty();
  const bool have_points = !o.from.empty() || !o.to.empty();
  if (have_file && have_points)
    return make_error(Status::kInvalidArgument, "give either --motion FILE or --from/--to, not both");
  if (have_file) return config::load_motion_file(o.motion);
  if (o.from.empty() || o.to.empty()) {
    return make_error(Status::kInvalidArgument, "a motion needs --motion FILE, or both --from X,Y,Z and --to X,Y,Z");
  }
  ROBOTENIS_ASSIGN_OR_RETURN(const Vec3 from, config::parse_point(o.from, "--from"));
  ROBOTENIS_ASSIGN_OR_RETURN(const Vec3 to, config::parse_point(o.to, "--to"));
  return std::vector<Vec3>{from, to};
}

/// The motion of the options, built and checked into `store` (store.path).
Result<void> motion_from(const MotionOptions& o, const RobotParams& params, config::MotionStore& store) {
  ROBOTENIS_ASSIGN_OR_RETURN(const std::vector<Vec3> waypoints, waypoints_from_options(o));
  config::MotionRequest r;
  r.vmax = o.vmax;
  r.amax = o.amax;
  r.pass_through = o.pass_through;
  return config::build_motion_from_waypoints(r, waypoints, params, store);
}

Result<int> run_dynamics(const MotionOptions& o) {
  ROBOTENIS_ASSIGN_OR_RETURN(const RobotParams params, config::load_robot(o.robot));
  ROBOTENIS_ASSIGN_OR_RETURN(const DynamicsModel model, config::parse_model(o.model));
  const DeltaKinematics kin(params);
  auto store = std::make_unique<config::MotionStore>();  // large fixed-capacity object: off the stack
  ROBOTENIS_TRY(motion_from(o, params, *store));
  const MotionPath& motion = *store->path;
  ROBOTENIS_ASSIGN_OR_RETURN(const std::vector<TorqueRow> rows,
                             torque_profile(motion, kin, InverseDynamics(params, model), params.control_period_s));
  std::string out = "t,x,y,z,alpha1,alpha2,alpha3,tau1,tau2,tau3\n";
  out.reserve(rows.size() * 160);
  char line[320];
  for (const TorqueRow& r : rows) {
    // 10 numbers of at most 24 characters each fit the line.
    (void)std::snprintf(line, sizeof line, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", r.t, r.p.x(), r.p.y(),
                        r.p.z(), r.alpha.x(), r.alpha.y(), r.alpha.z(), r.tau.x(), r.tau.y(), r.tau.z());
    out += line;
  }
  if (std::fwrite(out.data(), 1, out.size(), stdout) != out.size() || std::fflush(stdout) != 0) {
    return run_time_failure(make_error(Status::kIoError, "cannot write the torques to standard output"));
  }
  return 0;
}

Result<int> run_models(MotionOptions o) {
  if (!o.motion.empty()) o.from = o.to = "";
  ROBOTENIS_ASSIGN_OR_RETURN(const RobotParams params, config::load_robot(o.robot));
  const DeltaKinematics kin(params);
  auto store = std::make_unique<config::MotionStore>();
  ROBOTENIS_TRY(motion_from(o, params, *store));
  const MotionPath& motion = *store->path;
  const DynamicsModel models[3] = {DynamicsModel::kFull, DynamicsModel::kLumped, DynamicsModel::kMassless};
  std::vector<TorqueRow> profile[3];
  for (int m = 0; m < 3; ++m) {
    ROBOTENIS_ASSIGN_OR_RETURN(
        profile[m], torque_profile(motion, kin, InverseDynamics(params, models[m]), params.control_period_s));
  }
  double full_peak = 0.0;
  for (const TorqueRow& r : profile[0]) full_peak = std::max(full_peak, r.tau.cwiseAbs().maxCoeff());
  std::printf("Model comparison: %d segment(s), %.4f s, v_max %s m/s, a_max %s m/s^2\n", motion.segment_count(),
              motion.duration_s(), o.vmax.c_str(), o.amax.c_str());
  std::printf("%-9s %12s %12s %12s %22s\n", "model", "peak tau1", "peak tau2", "peak tau3", "max diff from full");
  std::printf("%-9s %12s %12s %12s %22s\n", "", "[N m]", "[N m]", "[N m]", "[% of full peak]");
  for (int m = 0; m < 3; ++m) {
    Vec3 peak = Vec3::Zero();
    double diff = 0.0;
    for (std::size_t k = 0; k < profile[m].size(); ++k) {
      peak = peak.cwiseMax(profile[m][k].tau.cwiseAbs());
      diff = std::max(diff, (profile[m][k].tau - profile[0][k].tau).cwiseAbs().maxCoeff());
    }
    char diff_text[32] = "-";
    if (m > 0) (void)std::snprintf(diff_text, sizeof diff_text, "%.1f %%", 100.0 * diff / full_peak);  // fits 32
    std::printf("%-9s %12.3f %12.3f %12.3f %22s\n", to_string(models[m]), peak.x(), peak.y(), peak.z(), diff_text);
  }
  std::printf("(paper, against a multibody model: its model within 12 %%, negligible forearms off by 48 %%)\n");
  if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
    return run_time_failure(make_error(Status::kIoError, "cannot write the table to standard output"));
  }
  return 0;
}

}  // namespace

void add_dynamics_commands(CLI::App& app, Commands& commands) {
  auto dyn_opt = std::make_shared<MotionOptions>();
  CLI::App* dyn =
      app.add_subcommand("dynamics", "Inverse dynamics of a motion: CSV t,x,y,z,alpha1..3,tau1..3 every 1 ms");
  add_motion_options(dyn, *dyn_opt);
  dyn->add_option("--model", dyn_opt->model, "forearm model: full, lumped or massless");
  commands.push_back({dyn, [dyn_opt] { return run_dynamics(*dyn_opt); }});

  auto cmp_opt = std::make_shared<MotionOptions>();
  cmp_opt->from = "0,0,0.75";
  cmp_opt->to = "-0.2,0.2,0.75";
  cmp_opt->vmax = "2";
  cmp_opt->amax = "39.24";
  CLI::App* cmp = app.add_subcommand("models",
                                     "The paper's model comparison: peak torques under full, lumped and massless "
                                     "forearms (default: the seed's test motion)");
  add_motion_options(cmp, *cmp_opt);
  cmp->get_option("--vmax")->required(false);
  cmp->get_option("--amax")->required(false);
  commands.push_back({cmp, [cmp_opt] { return run_models(*cmp_opt); }});
}

}  // namespace robotenis::tools
