// robotenis ik X Y Z  -> alpha1 alpha2 alpha3 [rad]
// robotenis fk A1 A2 A3 -> x y z [m]
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"

namespace robotenis::tools {
namespace {

struct KinOptions {
  std::vector<std::string> values;
  std::string robot;
};

Vec3 three_numbers(const std::vector<std::string>& v, const char* names[3]) {
  if (v.size() != 3) throw CliError("expected 3 numbers, got " + std::to_string(v.size()));
  return Vec3(parse_number(v[0], names[0]), parse_number(v[1], names[1]), parse_number(v[2], names[2]));
}

}  // namespace

void add_kinematics_commands(CLI::App& app) {
  auto ik_opt = std::make_shared<KinOptions>();
  CLI::App* ik = app.add_subcommand("ik", "Inverse kinematics: platform position X Y Z [m] -> alpha1 alpha2 alpha3 [rad]");
  ik->add_option("point", ik_opt->values, "X Y Z in metres (base frame, z down)")->expected(3)->required();
  ik->add_option("--robot", ik_opt->robot, "robot file (reference-robot.toml format)");
  ik->callback([ik_opt] {
    static const char* names[3] = {"X", "Y", "Z"};
    const Vec3 p = three_numbers(ik_opt->values, names);
    const DeltaKinematics kin(load_robot(ik_opt->robot));
    const Result<Vec3> a = kin.inverse_checked(p);
    if (!a.ok()) throw CliError("point rejected: " + describe(a.error()));
    std::printf("%.12g %.12g %.12g\n", a->x(), a->y(), a->z());
  });

  auto fk_opt = std::make_shared<KinOptions>();
  CLI::App* fk = app.add_subcommand("fk", "Forward kinematics: arm angles A1 A2 A3 [rad] -> x y z [m]");
  fk->add_option("angles", fk_opt->values, "alpha1 alpha2 alpha3 in radians (positive downward)")->expected(3)->required();
  fk->add_option("--robot", fk_opt->robot, "robot file (reference-robot.toml format)");
  fk->callback([fk_opt] {
    static const char* names[3] = {"A1", "A2", "A3"};
    const Vec3 alpha = three_numbers(fk_opt->values, names);
    const DeltaKinematics kin(load_robot(fk_opt->robot));
    const Error lim = kin.check_joint_limits(alpha);
    if (lim.code != Status::kOk) throw CliError("angles rejected: " + describe(lim));
    const Result<Vec3> p = kin.forward(alpha);
    if (!p.ok()) throw CliError("angles rejected: " + describe(p.error()));
    const Error ws = kin.check_workspace(*p);
    if (ws.code != Status::kOk) throw CliError("angles rejected: the platform would be outside the workspace: " + describe(ws));
    std::printf("%.12g %.12g %.12g\n", p->x(), p->y(), p->z());
  });
}

}  // namespace robotenis::tools
