// robotenis: the command line of the RoboTenis controller.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"robotenis: kinematics, dynamics and simulation of the RoboTenis Delta robot"};
  app.require_subcommand(1);
  robotenis::tools::add_kinematics_commands(app);
  robotenis::tools::add_dynamics_commands(app);
  robotenis::tools::add_sim_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
    return 0;
  } catch (const CLI::RequiredError& e) {
    if (argc > 1 && argv[1][0] != '-' && app.get_subcommands().empty()) {
      std::fprintf(stderr, "robotenis: error: unknown subcommand '%s' (see robotenis --help)\n", argv[1]);
    } else {
      std::fprintf(stderr, "robotenis: error: %s (see robotenis --help)\n", e.what());
    }
    return 2;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "robotenis: error: %s (see robotenis --help)\n", e.what());
    return 2;
  } catch (const robotenis::tools::CliError& e) {
    std::fprintf(stderr, "robotenis: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robotenis: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
