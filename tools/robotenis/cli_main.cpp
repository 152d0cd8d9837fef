#include "cli_main.hpp"

#include <cstdio>
#include <exception>

#include "cli_common.hpp"

namespace robotenis::tools {

int run_cli(CLI::App& app, int argc, char** argv, const char* prog, const std::function<int()>& body) {
  try {
    app.parse(argc, argv);
    return body();
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
    return 0;
  } catch (const CLI::RequiredError& e) {
    // A program with subcommands, called with a word that is none of them.
    if (!app.get_subcommands({}).empty() && argc > 1 && argv[1][0] != '-' && app.get_subcommands().empty()) {
      std::fprintf(stderr, "%s: error: unknown subcommand '%s' (see %s --help)\n", prog, argv[1], prog);
    } else {
      std::fprintf(stderr, "%s: error: %s (see %s --help)\n", prog, e.what(), prog);
    }
    return 2;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: error: %s (see %s --help)\n", prog, e.what(), prog);
    return 2;
  } catch (const CliError& e) {
    std::fprintf(stderr, "%s: error: %s\n", prog, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", prog, e.what());
    return 1;
  }
}

}  // namespace robotenis::tools
