// robotenis: the command line of the RoboTenis controller.
#include <CLI/CLI.hpp>

#include "cli_main.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"robotenis: kinematics, dynamics and simulation of the RoboTenis Delta robot"};
  app.require_subcommand(1);
  robotenis::tools::add_kinematics_commands(app);
  robotenis::tools::add_dynamics_commands(app);
  robotenis::tools::add_sim_command(app);
  return robotenis::tools::run_cli(app, argc, argv, "robotenis", [] { return 0; });
}
