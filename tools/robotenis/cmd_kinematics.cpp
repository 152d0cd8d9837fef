// robotenis ik X Y Z  -> alpha1 alpha2 alpha3 [rad]
// robotenis fk A1 A2 A3 -> x y z [m]
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "kinematics/kinematics.hpp"
#include "tools/cli/cli_main.hpp"

namespace robotenis::tools {
namespace {

/// Three numbers on a line of standard output; a failed write is a run-time failure (exit 1).
int print_point(const Vec3& v) {
  if (std::printf("%.12g %.12g %.12g\n", v.x(), v.y(), v.z()) < 0 || std::fflush(stdout) != 0) {
    return run_time_failure(make_error(Status::kIoError, "cannot write to standard output"));
  }
  return 0;
}

struct KinOptions {
  std::vector<std::string> values;
  std::string robot;
};

Result<Vec3> three_numbers(const std::vector<std::string>& v, const char* const names[3]) {
  if (v.size() != 3) return make_error(Status::kInvalidArgument, "expected 3 numbers, got %zu", v.size());
  Vec3 out;
  for (int k = 0; k < 3; ++k) {
    ROBOTENIS_ASSIGN_OR_RETURN(out[k], config::parse_number(v[static_cast<std::size_t>(k)], names[k]));
  }
  return out;
}

Result<int> run_ik(const KinOptions& o) {
  static const char* const names[3] = {"X", "Y", "Z"};
  ROBOTENIS_ASSIGN_OR_RETURN(const Vec3 p, three_numbers(o.values, names));
  ROBOTENIS_ASSIGN_OR_RETURN(const RobotParams params, config::load_robot(o.robot));
  const DeltaKinematics kin(params);
  const Result<Vec3> a = kin.inverse_checked(p);
  if (!a.ok()) return with_context(a.error(), "point rejected");
  return print_point(*a);
}

Result<int> run_fk(const KinOptions& o) {
  static const char* const names[3] = {"A1", "A2", "A3"};
  ROBOTENIS_ASSIGN_OR_RETURN(const Vec3 alpha, three_numbers(o.values, names));
  ROBOTENIS_ASSIGN_OR_RETURN(const RobotParams params, config::load_robot(o.robot));
  const DeltaKinematics kin(params);
  const Result<void> lim = kin.check_joint_limits(alpha);
  if (!lim.ok()) return with_context(lim.error(), "angles rejected");
  const Result<Vec3> p = kin.forward(alpha);
  if (!p.ok()) return with_context(p.error(), "angles rejected");
  const Result<void> ws = kin.check_workspace(*p);
  if (!ws.ok()) return with_context(ws.error(), "angles rejected: the platform would be outside the workspace");
  return print_point(*p);
}

}  // namespace

void add_kinematics_commands(CLI::App& app, Commands& commands) {
  auto ik_opt = std::make_shared<KinOptions>();
  CLI::App* ik =
      app.add_subcommand("ik", "Inverse kinematics: platform position X Y Z [m] -> alpha1 alpha2 alpha3 [rad]");
  ik->add_option("point", ik_opt->values, "X Y Z in metres (base frame, z down)")->expected(3)->required();
  ik->add_option("--robot", ik_opt->robot, "robot file (reference-robot.toml format)");
  commands.push_back({ik, [ik_opt] { return run_ik(*ik_opt); }});

  auto fk_opt = std::make_shared<KinOptions>();
  CLI::App* fk = app.add_subcommand("fk", "Forward kinematics: arm angles A1 A2 A3 [rad] -> x y z [m]");
  fk->add_option("angles", fk_opt->values, "alpha1 alpha2 alpha3 in radians (positive downward)")
      ->expected(3)
      ->required();
  fk->add_option("--robot", fk_opt->robot, "robot file (reference-robot.toml format)");
  commands.push_back({fk, [fk_opt] { return run_fk(*fk_opt); }});
}

}  // namespace robotenis::tools
