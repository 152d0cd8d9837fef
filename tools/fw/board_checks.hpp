// robotenis-fw's two board modes, run instead of a motion:
//   --latency-test SECONDS  the 1 ms loop alone at the configured priority and CPU:
//                           the wake-up lateness (min, p50, p99, p99.9, max) and a verdict
//   --preflight             what the board needs before the first motion, pass/fail and the fix
#pragma once

#include <string>

#include "core/status.hpp"

namespace robotenis::tools {

struct BoardCheckOptions {
  std::string iface;  // the CAN interface (preflight)
  std::string robot;  // the robot file ("" = the reference robot)
  std::string json;   // the latency report as JSON ("" = none)
  int priority = 80;  // SCHED_FIFO, 0 for none
  int cpu = -1;       // -1: no pinning
  double seconds = 10.0;
};

/// The latency test: prints the report; exit 0 when it passes the budget, 1 when not.
/// @retval the error of a bad duration or an unwritable JSON file
Result<int> run_latency_test_mode(const BoardCheckOptions& o);

/// The preflight: prints every item; exit 0 when all pass, 1 when one fails
/// (0 in any case with `advisory`, for a service's ExecStartPre that only reports).
Result<int> run_preflight_mode(const BoardCheckOptions& o, bool advisory);

}  // namespace robotenis::tools
