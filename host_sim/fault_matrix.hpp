// The fault matrix: every fault kind the simulation can inject, on every
// drive (once for the kinds that concern the whole bus), at every phase of a
// run, each flown over the CAN stack and judged from the plant's truth.
//
// The phases are instants of a nominal run (no fault) of the same motion:
//   bring-up     half way through the drives' enabling
//   approach     half way from the first tick of the approach to the motion's start
//   peak-speed   the tick of the largest platform speed of the motion
//   peak-torque  the tick of the largest drive torque of the motion
//   during-stop  an operator stop at the tick of peak speed, the fault
//                kDuringStopDelayTicks later, while the robot decelerates
// The target-stream-stop kind concerns the target mode: its cells fly a
// stream of four targets from the ready point (over CAN) that stops at one of
// stream_phases() (before the first target, while the robot flies to one, on
// its way back); a continue must end at rest at the ready point.
// Besides the cells, the matrix has one row "operator-stop" (no fault, an
// operator stop at peak speed: the stopping distance from the motion's peak
// speed) and one row per kind that is not applicable, with its reason.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "host_sim/simulation.hpp"

namespace robotenis::host_sim {

/// Why a run was uncontrolled (StopReport::reason): a drive that no longer
/// obeys its commands (its torque lost or limited, in Fault, or no command
/// reaching it with the bus off), where physics forbids the controller to keep
/// the platform inside the workspace + margin; or any other stop that was not
/// controlled, which is the controller's failing.
inline constexpr const char* kReasonDriveNotObeying = "drive_not_obeying";
inline constexpr const char* kReasonStopFailed = "stop_failed";

/// The reason for `report` (uncontrolled) after `injected`; "" for a run that was not uncontrolled.
std::string uncontrolled_reason(BusFault::Kind injected, const StopReport& report);
/// The reason in words, for the summary.
const char* reason_text(const std::string& reason);

/// How long after the operator stop the during-stop fault comes. [ticks]
inline constexpr std::uint64_t kDuringStopDelayTicks = 20;

struct MatrixCell {
  std::string fault;  // the --fault name, or "operator-stop"
  int drive = 0;      // 1..3, 0 for the whole bus
  std::string phase;  // bring-up, approach, peak-speed, peak-torque, during-stop; a StreamPhase's name for
                      // target-stream-stop; "-" if not applicable
  std::uint64_t injection_tick = 0;
  std::string not_applicable;  // why the kind cannot be injected (outcome "not_applicable")
  StopReport stop{};
  std::string stop_reason;             // the controller's, "" if it did not stop
  double peak_torque_Nm = 0.0;         // largest drive torque over the run
  double max_position_error_mm = 0.0;  // over the motion flown, plant truth vs desired
  std::string outcome;                 // controlled_stop, continued, uncontrolled, not_applicable
  std::string reason;                  // uncontrolled: kReasonDriveNotObeying or kReasonStopFailed
};

struct FaultMatrix {
  RunInstants instants{};  // of the nominal run
  double nominal_peak_speed_mps = 0.0;
  std::vector<MatrixCell> cells;
};

/// A phase of the target-stream-stop cells: the stream sends nothing from stop_s (motion clock) on.
struct StreamPhase {
  const char* name;
  double stop_s;
};
const StreamPhase* stream_phases(std::size_t& count);

/// Runs the matrix for `motion` with the options `base` (its bus and fault
/// are replaced: every run is over CAN). `progress`, if set, is called after
/// each cell. The nominal run must complete.
/// @retval the validation error of the motion, or kFault if the nominal run does not complete
Result<FaultMatrix> run_fault_matrix(const RobotParams& params, const MotionPath& motion, const SimOptions& base,
                                     const std::function<void(const MatrixCell&)>& progress = {});

}  // namespace robotenis::host_sim
