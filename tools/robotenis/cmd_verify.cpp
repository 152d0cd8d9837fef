// robotenis verify --mujoco: the paper's Figs. 4 and 5 with MuJoCo in ADAMS's
// place. Along a motion, every 1 ms, the torques MuJoCo needs to follow it
// (host_sim/mujoco: the robot file as an MJCF model, mj_inverse of the
// closed-loop state) beside the project's inverse dynamics with each forearm
// model; the largest difference as % of MuJoCo's peak torque, per motion and
// model. Without MuJoCo in the build the command says so and exits 2.
#include <sys/stat.h>
#include <unistd.h>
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
#include "config/motion_request.hpp"
#include "config/robot_file.hpp"
#include "tools/cli/cli_common.hpp"
#include "tools/cli/cli_main.hpp"
#ifdef ROBOTENIS_HAVE_MUJOCO
#include <mujoco/mujoco.h>

#include "host_sim/mujoco/torque_comparison.hpp"
#endif

namespace robotenis::tools {
namespace {

struct VerifyOptions {
  bool mujoco = false;
  std::string motion;  // "" = seed and tabletennis
  std::string vmax = "4", amax = "98.1", robot, json, plot;
};

#ifdef ROBOTENIS_HAVE_MUJOCO

struct NamedMotion {
  std::string name;
  config::MotionRequest request;
  std::vector<Vec3> waypoints;  // empty: request.file (or the built-in motion)
};

/// The motions of --motion: seed (the seed's test motion, tools/data/motion-seed.csv:
/// (0, 0, 0.75) -> (-0.2, 0.2, 0.75) m at 2 m/s, 4 g), tabletennis (the built-in
/// 20-segment motion at 4 m/s, 10 g), or a motion file under --vmax/--amax; both named ones without it.
Result<std::vector<NamedMotion>> motions_of(const VerifyOptions& o) {
  NamedMotion seed{"seed", {}, {Vec3(0.0, 0.0, 0.75), Vec3(-0.2, 0.2, 0.75)}};
  seed.request.vmax = "2";
  seed.request.amax = "39.24";
  const NamedMotion tabletennis{"tabletennis", {}, {}};
  if (o.motion.empty()) return std::vector<NamedMotion>{seed, tabletennis};
  if (o.motion == "seed") return std::vector<NamedMotion>{seed};
  if (o.motion == "tabletennis") return std::vector<NamedMotion>{tabletennis};
  if (!std::ifstream(o.motion)) {
    return make_error(Status::kInvalidArgument, "--motion: '%s' is not seed, tabletennis or a readable motion file",
                      o.motion.c_str());
  }
  NamedMotion file{o.motion, {}, {}};
  file.request.file = o.motion;
  file.request.vmax = o.vmax;
  file.request.amax = o.amax;
  return std::vector<NamedMotion>{file};
}

Result<void> make_plot_dir(const std::string& dir) {
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    return make_error(Status::kIoError, "--plot: cannot create '%s': %s", dir.c_str(), std::strerror(errno));
  }
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || ::access(dir.c_str(), W_OK) != 0) {
    return make_error(Status::kIoError, "--plot: '%s' is not a writable folder", dir.c_str());
  }
  return {};
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// The plotting script: the source tree's, or the installed package's.
std::string plot_script() {
  const std::string in_tree = std::string(ROBOTENIS_SOURCE_DIR) + "/tools/plot_verify.py";
  return ::access(in_tree.c_str(), R_OK) == 0 ? in_tree : std::string("/usr/share/robotenis/plot_verify.py");
}

/// File-name stem of a motion: its name, or the file's base name without .csv.
std::string stem_of(const std::string& name) {
  std::string s = name.substr(name.find_last_of('/') + 1);
  if (s.size() > 4 && s.compare(s.size() - 4, 4, ".csv") == 0) s.resize(s.size() - 4);
  return s;
}

Result<void> write_curves(const std::string& path, const mujoco::TorqueComparison& c) {
  std::ofstream f(path);
  f << "t,tau_mujoco1,tau_mujoco2,tau_mujoco3,tau_full1,tau_full2,tau_full3,tau_lumped1,tau_lumped2,tau_lumped3,"
       "tau_massless1,tau_massless2,tau_massless3\n";
  char line[512];
  for (const mujoco::TorqueSample& s : c.samples) {
    int n = std::snprintf(line, sizeof line, "%.6f,%.9g,%.9g,%.9g", s.t_s, s.tau_mujoco_Nm.x(), s.tau_mujoco_Nm.y(),
                          s.tau_mujoco_Nm.z());
    for (const Vec3& t : s.tau_model_Nm) {
      n += std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), ",%.9g,%.9g,%.9g", t.x(), t.y(), t.z());
    }
    f << line << "\n";
  }
  f.flush();
  if (!f) return make_error(Status::kIoError, "--plot: cannot write '%s'", path.c_str());
  return {};
}

Result<void> plot(const std::string& dir, const std::string& motion, const mujoco::TorqueComparison& c) {
  const std::string base = dir + "/verify-" + stem_of(motion);
  ROBOTENIS_TRY(write_curves(base + ".csv", c));
  const std::string cmd = "/usr/bin/python3 " + shell_quote(plot_script()) + " " + shell_quote(base + ".csv") + " " +
                          shell_quote(base + ".png") + " " + shell_quote(motion) + " >/dev/null";
  if (std::system(cmd.c_str()) != 0) return make_error(Status::kIoError, "plotting failed (%s)", cmd.c_str());
  return {};
}

const char* paper_figure(DynamicsModel m) {
  switch (m) {
    case DynamicsModel::kFull: return "12 %";
    case DynamicsModel::kMassless: return "48 %";
    case DynamicsModel::kLumped: break;
  }
  return "-";
}

Result<int> run_verify(const VerifyOptions& o) {
  if (!o.mujoco) return make_error(Status::kInvalidArgument, "nothing to verify: give --mujoco");
  ROBOTENIS_TRY(check_output_file(o.json, "--json"));
  ROBOTENIS_ASSIGN_OR_RETURN(const std::vector<NamedMotion> motions, motions_of(o));
  ROBOTENIS_ASSIGN_OR_RETURN(const RobotParams params, config::load_robot(o.robot));
  if (!o.plot.empty()) ROBOTENIS_TRY(make_plot_dir(o.plot));
  ROBOTENIS_ASSIGN_OR_RETURN(std::unique_ptr<mujoco::MujocoRobot> robot, mujoco::MujocoRobot::load(params));
  auto store = std::make_unique<config::MotionStore>();
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  std::printf(
      "robotenis verify --mujoco: the project's inverse dynamics against MuJoCo %d.%d.%d (mj_inverse), every %g ms\n",
      mj_version() / 100, mj_version() / 10 % 10, mj_version() % 10, 1e3 * params.control_period_s);
  std::printf("%-14s %-9s %14s %14s %16s %14s\n", "motion", "model", "peak [N m]", "max diff [N m]", "max diff [% pk]",
              "paper (ADAMS)");
  for (const NamedMotion& nm : motions) {
    if (nm.waypoints.empty()) {
      ROBOTENIS_TRY(config::build_motion(nm.request, params, *store));
    } else {
      ROBOTENIS_TRY(config::build_motion_from_waypoints(nm.request, nm.waypoints, params, *store));
    }
    ROBOTENIS_ASSIGN_OR_RETURN(const mujoco::TorqueComparison c,
                               mujoco::compare_torques(*robot, params, *store->path, params.control_period_s));
    for (const mujoco::ModelGap& g : c.gaps) {
      std::printf("%-14s %-9s %14.3f %14.3g %14.3g %% %14s\n", stem_of(nm.name).c_str(), to_string(g.model),
                  c.peak_mujoco_Nm, g.max_diff_Nm, g.max_diff_percent, paper_figure(g.model));
      out.push_back({{"motion", nm.name}, {"model", to_string(g.model)}, {"max_diff_percent", g.max_diff_percent}});
    }
    std::printf("%-14s closed loops in MuJoCo's kinematics: %.2g m, %.2g m/s, %.2g m/s^2; force balance %.2g\n", "",
                c.worst_loops.position_m, c.worst_loops.velocity_m_s, c.worst_loops.acceleration_m_s2,
                c.worst_force_residual);
    if (!o.plot.empty()) ROBOTENIS_TRY(plot(o.plot, nm.name, c));
  }
  if (std::fflush(stdout) != 0) return run_time_failure(make_error(Status::kIoError, "cannot write the table"));
  if (!o.json.empty()) {
    std::ofstream f(o.json);
    f << out.dump(2) << "\n";
    f.flush();
    if (!f) return run_time_failure(make_error(Status::kIoError, "--json: cannot write '%s'", o.json.c_str()));
  }
  return 0;
}

#else  // no MuJoCo in this build

Result<int> run_verify(const VerifyOptions& o) {
  if (!o.mujoco) return make_error(Status::kInvalidArgument, "nothing to verify: give --mujoco");
  return make_error(Status::kInvalidArgument,
                    "--mujoco: this build has no MuJoCo (install libmujoco-dev and libqhull-dev, "
                    "tools/install-deps.sh, and configure again)");
}

#endif

}  // namespace

void add_verify_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<VerifyOptions>();
  CLI::App* sub = app.add_subcommand(
      "verify", "The project's dynamic model against an independent multibody engine (the paper's Figs. 4 and 5)");
  sub->add_flag("--mujoco", o->mujoco, "against MuJoCo's inverse dynamics of the same robot and motion");
  sub->add_option("--motion", o->motion, "seed, tabletennis or a motion file (default: seed and tabletennis)");
  sub->add_option("--vmax", o->vmax, "speed limit of a motion file [m/s] (default 4)");
  sub->add_option("--amax", o->amax, "acceleration limit of a motion file [m/s^2] (default 98.1)");
  sub->add_option("--robot", o->robot, "robot file (reference-robot.toml format)");
  sub->add_option("--json", o->json, "write [{motion, model, max_diff_percent}]");
  sub->add_option("--plot", o->plot, "write the torque curves (verify-MOTION.csv and .png) into this folder");
  commands.push_back({sub, [o] { return run_verify(*o); }});
}

}  // namespace robotenis::tools
