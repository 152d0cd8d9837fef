// Each subcommand of `robotenis` registers itself on the CLI11 app. A
// subcommand's callback throws CliError on bad input; main() prints it.
#pragma once

#include <CLI/CLI.hpp>

namespace robotenis::tools {

void add_kinematics_commands(CLI::App& app);  // ik, fk
void add_dynamics_commands(CLI::App& app);    // dynamics, models
void add_sim_command(CLI::App& app);          // sim

}  // namespace robotenis::tools
