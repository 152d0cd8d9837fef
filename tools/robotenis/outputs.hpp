// What the commands that write results share: a JSON file written whole (never
// half a file for a reader), the plots folder checked before any work, the
// Python plotting scripts run on what was written, and a run's exit status.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/status.hpp"
#include "host_sim/simulation.hpp"

namespace robotenis::tools {

using Json = nlohmann::ordered_json;

/// Writes `j` to `path`: a regular file (or a new one) atomically, through a
/// temporary file renamed over it; anything else (a terminal, a pipe, /dev/stdout) directly.
/// @retval kIoError  the file cannot be written (the message names it)
Result<void> write_json(const std::string& path, const Json& j);

/// Creates `dir` if needed and checks that it is a writable folder; the error names `option`.
Result<void> check_plot_dir(const std::string& dir, const char* option = "--plots");

/// The plotting script `name` (e.g. "plot_run.py"): the source tree's, or the installed package's.
std::string plot_script(const char* name);

/// Runs `python3 <script> <args...>` with its output discarded.
/// @retval kIoError  it failed (the message has the command)
Result<void> run_plotter(const char* script, const std::vector<std::string>& args);

/// The exit status of a run (sim, play): 0 flown to its end, 3 a controlled stop, 4 uncontrolled.
int exit_status(const host_sim::StopReport& r);

}  // namespace robotenis::tools
