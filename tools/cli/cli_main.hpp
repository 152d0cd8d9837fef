// The shared main() of the project's command-line programs (robotenis,
// robotenis-fw, robotenis-plant): parse, run, and turn every failure into one
// line on stderr and an exit status.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

#include "core/status.hpp"

namespace robotenis::tools {

/// Exit status of a run that failed on bad input (a failed Result from the body, a bad option).
inline constexpr int kExitBadInput = 2;
/// Exit status of a run that failed at run time (the body returns it itself).
inline constexpr int kExitFailure = 1;

/// Prints "prog: error: <message>" on stderr.
void print_error(const char* prog, const Error& e);

/// Runs `body` (a program's whole main) and turns anything it throws (an
/// out-of-memory, a command-line library's own error) into
/// "prog: error: internal: <what>" and kExitFailure: no exception leaves main.
int guarded_main(const char* prog, const std::function<int()>& body) noexcept;

/// Parses argv into `app`, then runs `body()`: its exit status, or, when it
/// fails, "prog: error: <message>" and kExitBadInput. For apps with
/// subcommands, `body` runs the one that was parsed.
int run_cli(CLI::App& app, int argc, char** argv, const char* prog, const std::function<Result<int>()>& body);

}  // namespace robotenis::tools
