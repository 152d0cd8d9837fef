// The shared main() of the project's command-line programs (robotenis,
// robotenis-fw, robotenis-plant): parse, run, and turn every failure into one
// line on stderr and an exit status (2 bad input, 1 other errors).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace robotenis::tools {

/// Parses argv into `app`, then returns `body()` (for apps whose work is in
/// subcommand callbacks, `body` may just return 0). `prog` prefixes messages.
int run_cli(CLI::App& app, int argc, char** argv, const char* prog, const std::function<int()>& body);

}  // namespace robotenis::tools
