// The shared main() of the project's command-line programs (robotenis,
// robotenis-fw, robotenis-plant): parse, run, and turn every failure into one
// line on stderr and an exit status.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

#include "core/status.hpp"

namespace robotenis::tools {

// The exit statuses of every program (robotenis, robotenis-fw, robotenis-plant),
// the same meaning in each:
//   0  done: the run did what it was asked
//   1  a failure at run time that is not the robot's (I/O, the OS, an internal error)
//   2  bad input: an option, a file or a motion was refused; nothing moved
//   3  the robot was stopped before the end, in a controlled stop (its reason is reported)
//   4  the stop was not controlled: a workspace or joint limit was touched, or a
//      drive did not end disabled (reported with what was touched)
/// Exit status of a run that failed at run time (the body returns it itself).
inline constexpr int kExitFailure = 1;
/// Exit status of a run that failed on bad input (a failed Result from the body, a bad option).
inline constexpr int kExitBadInput = 2;
/// Exit status of a run that ended in a controlled stop before the motion's end.
inline constexpr int kExitStopped = 3;
/// Exit status of a run whose stop touched a limit or left a drive enabled.
inline constexpr int kExitUncontrolled = 4;

/// Prints "prog: error: <message>" on stderr.
void print_error(const char* prog, const Error& e);

/// Runs `body` (a program's whole main) and turns anything it throws (an
/// out-of-memory, a command-line library's own error) into
/// "prog: error: internal: <what>" and kExitFailure: no exception leaves main.
int guarded_main(const char* prog, const std::function<int()>& body) noexcept;

/// For a body that fails at run time, after its input was accepted (e.g. an
/// output file that cannot be written once the run is over): prints
/// "prog: error: <message>" (prog as given to run_cli) and returns kExitFailure,
/// which the body returns as its exit status.
int run_time_failure(const Error& e);

/// Parses argv into `app`, then runs `body()`: its exit status, or, when it
/// fails, "prog: error: <message>" and kExitBadInput (a failed Result from the
/// body means bad input; run-time failures go through run_time_failure()). For apps with
/// subcommands, `body` runs the one that was parsed.
int run_cli(CLI::App& app, int argc, char** argv, const char* prog, const std::function<Result<int>()>& body);

}  // namespace robotenis::tools
