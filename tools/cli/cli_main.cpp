#include "tools/cli/cli_main.hpp"

#include <cstdio>
#include <exception>

#include "config/parse.hpp"

namespace robotenis::tools {
namespace {

const char* g_prog = "robotenis";  // set by run_cli

}  // namespace

void print_error(const char* prog, const Error& e) {
  std::fprintf(stderr, "%s: error: %s\n", prog, config::describe(e).c_str());
}

int run_time_failure(const Error& e) {
  print_error(g_prog, e);
  return kExitFailure;
}

int guarded_main(const char* prog, const std::function<int()>& body) noexcept {
  try {
    return body();
  } catch (const std::exception& e) {
    (void)std::fprintf(stderr, "%s: error: internal: %s\n", prog, e.what());
  } catch (...) {
    (void)std::fprintf(stderr, "%s: error: internal: unknown exception\n", prog);
  }
  return kExitFailure;
}

int run_cli(CLI::App& app, int argc, char** argv, const char* prog, const std::function<Result<int>()>& body) {
  g_prog = prog;
  try {
    app.parse(argc, argv);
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
    return kExitBadInput;
  } catch (const CLI::ConfigError& e) {
    // CLI11 says "INI was not able to parse KEY" for a key that is no option.
    std::string what = e.what();
    const std::string tag = "was not able to parse ";
    const std::size_t at = what.find(tag);
    if (at != std::string::npos) what = "unknown key '" + what.substr(at + tag.size()) + "'";
    std::fprintf(stderr, "%s: error: --config: %s (each key is one of the options in %s --help)\n", prog, what.c_str(),
                 prog);
    return kExitBadInput;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: error: %s (see %s --help)\n", prog, e.what(), prog);
    return kExitBadInput;
  }
  const Result<int> status = body();
  if (!status.ok()) {
    print_error(prog, status.error());
    return kExitBadInput;
  }
  return *status;
}

}  // namespace robotenis::tools
