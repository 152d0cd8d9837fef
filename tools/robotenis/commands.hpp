// Each subcommand of `robotenis` registers itself on the CLI11 app with the
// function that runs it; main() runs the one that was parsed. A subcommand
// returns its exit status, or the error that run_cli prints (exit 2).
#pragma once

#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/status.hpp"
#include "tools/cli/plant_cli.hpp"

namespace robotenis::tools {

struct Command {
  CLI::App* app = nullptr;
  std::function<Result<int>()> run;
};
using Commands = std::vector<Command>;

void add_kinematics_commands(CLI::App& app, Commands& commands);  // ik, fk
void add_dynamics_commands(CLI::App& app, Commands& commands);    // dynamics, models
void add_sim_command(CLI::App& app, Commands& commands);          // sim
void add_check_command(CLI::App& app, Commands& commands);        // check
void add_send_target_command(CLI::App& app, Commands& commands);  // send-target
void add_play_command(CLI::App& app, Commands& commands);         // play
void add_verify_command(CLI::App& app, Commands& commands);       // verify (--mujoco)
void add_identify_command(CLI::App& app, Commands& commands);     // identify

/// --plant mujoco's engine in this build (cmd_sim.cpp): null without MuJoCo.
EngineMaker mujoco_engine_maker();

}  // namespace robotenis::tools
