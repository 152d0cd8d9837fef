// robotenis: the command line of the RoboTenis controller.
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "tools/cli/cli_main.hpp"

namespace {

int program(int argc, char** argv) {
  using namespace robotenis;
  CLI::App app{"robotenis: kinematics, dynamics and simulation of the RoboTenis Delta robot"};
  app.require_subcommand(1);
  tools::Commands commands;
  tools::add_kinematics_commands(app, commands);
  tools::add_dynamics_commands(app, commands);
  tools::add_sim_command(app, commands);
  tools::add_check_command(app, commands);
  tools::add_send_target_command(app, commands);
  tools::add_play_command(app, commands);
  tools::add_verify_command(app, commands);
  tools::add_identify_command(app, commands);
  return tools::run_cli(app, argc, argv, "robotenis", [&]() -> Result<int> {
    for (const tools::Command& c : commands) {
      if (c.app->parsed()) return c.run();
    }
    return make_error(Status::kInvalidArgument, "no subcommand (see robotenis --help)");
  });
}

}  // namespace

int main(int argc, char** argv) {
  return robotenis::tools::guarded_main("robotenis", [&] { return program(argc, argv); });
}
