// The host-in-the-loop simulation: the controller, exactly as it runs on the
// board (the same Controller, the same Scheduler, the same task order), flying
// a motion against the software plant in lock step, tick by tick.
//
// Time: the controller sees only the tick index, and the scheduler's clock
// advances one control period a tick in lock step with the plant; within a
// tick it runs on the wall clock the caller injects (SimOptions::wall_clock),
// so the task execution times (and overruns) are real measurements while the
// run stays deterministic.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "controller/controller.hpp"
#include "host_sim/drive_side.hpp"
#include "host_sim/plant.hpp"
#include "planning/target.hpp"
#include "scheduler/clock.hpp"
#include "system/controller_stack.hpp"

namespace robotenis::host_sim {

struct SimOptions {
  ControllerConfig controller{};
  PlantOptions plant{};
  /// The robot the controller is built on (its kinematics and feed-forward), when it is not the
  /// plant's: a model of it (config::check_model_robot), e.g. identified from a log. The plant
  /// keeps the robot it is given (times PlantOptions::mass_scale).
  std::optional<RobotParams> model_robot{};
  SimBus bus = SimBus::kDirect;
  BusFault fault{};
  /// An operator stop requested at this simulation time (< 0: none): e.g. to
  /// inject a fault during a stop.
  double operator_stop_at_s = -1.0;
  /// A run whose stop has begun ends at the latest this long after it began
  /// (it ends earlier once the controller is finished).
  double stop_window_s = 1.5;
  bool record_log = true;
  /// Give up (and report) if the run has not finished after the motion's
  /// duration plus this much.
  double timeout_margin_s = 2.0;
  /// The host's clock, for the task execution times, the overruns and the
  /// real-time factor; nullptr: none of them is measured (they read 0). It
  /// never changes what is simulated.
  const Clock* wall_clock = nullptr;
  /// Called just before the first tick and just after the last one, with
  /// everything built: e.g. to count allocations in the loop alone.
  std::function<void()> on_loop_start, on_loop_end;
};

/// One row of the per-tick log.
struct LogRow {
  double t_s;                                    // simulation time
  double motion_time_s;                          // time along the motion
  std::uint8_t state;                            // ControllerState
  std::uint8_t segment;                          // 1-based, 0 outside the motion
  std::array<double, 3> p_d_m, p_m;              // desired and actual (plant truth) platform position
  std::array<double, 3> v_m_s;                   // actual platform velocity
  std::array<double, 3> a_m_s2;                  // actual platform acceleration
  std::array<double, 3> alpha_d_rad, alpha_rad;  // desired, measured (encoders)
  std::array<double, 3> alpha_dot_rad_s;         // the controller's rate estimate
  std::array<double, 3> alpha_dot_d_rad_s;       // desired rate (at the feed-forward instant)
  std::array<double, 3> alpha_dot_true_rad_s;    // the plant's true rate
  std::array<double, 3> tau_d_Nm, velocity_ref_rad_s, drive_torque_Nm;
  // The target mode only: the decision taken on this tick (0: none), the
  // target it concerns (its number in the stream) and the rejection's code.
  std::uint32_t target_id;
  std::uint8_t target_verdict;  // 1 + TargetVerdict (1 accepted, 2 rejected, 3 superseded, 4 met)
  std::uint8_t target_reason;   // TargetRejection
};

/// A target of a replayed stream: sent to the controller's inbox at t_send on the motion clock.
struct SimTarget {
  double t_send_s = 0.0;
  TargetRequest request{};
};

/// What became of a target, measured on the simulated robot (plant truth).
struct TargetOutcome {
  std::string status;         // "met", "superseded", "rejected", "unsent" (the stream stopped before it)
  std::string reason;         // the rejection's, "" otherwise
  double decided_at_s = 0.0;  // motion clock of its decision (acceptance or rejection)
  /// met: |p(t_arrive) - p_target| and |v(t_arrive) - v_target| of the platform.
  double arrival_position_error_mm = 0.0;
  double arrival_velocity_error_mps = 0.0;
};

struct SegmentError {
  double max_mm = 0.0;
  double rms_mm = 0.0;
};

struct TaskTiming {
  std::string name;
  double min_us = 0.0, mean_us = 0.0, max_us = 0.0;
};

/// How a run ended, from the plant's truth (not from what the controller believed).
struct StopReport {
  /// "continued": the motion was flown to its end; "controlled_stop": stopped
  /// before the end, to a standstill, every drive disabled (below
  /// kDisableSpeedMps), no limit touched; "uncontrolled": a workspace or joint
  /// limit was touched, a drive was still enabled, the drives were disabled
  /// at speed, or the robot was still moving when the run ended (`why` says which).
  std::string outcome;
  std::string why;
  /// Uncontrolled: "drive_not_obeying" (a drive no longer obeys: physics forbids keeping the
  /// platform inside) or "stop_failed" (host_sim/fault_matrix.hpp); "" otherwise.
  std::string reason;
  bool fault_injected = false;
  std::uint64_t injection_tick = 0;  // the tick the fault was injected on
  bool detected = false;             // the controller began a stop
  std::uint64_t detected_tick = 0;   // the first tick of the stop
  double speed_at_detection_mps = 0.0;
  double speed_at_disable_mps = 0.0;  // platform speed when every drive was off (what the brakes had to hold)
  bool standstill = false;            // the platform came to rest (below kStandstillMps) and stayed
  double stop_time_s = 0.0;           // from the first tick of the stop to standstill (or to the end of the run)
  double stop_distance_mm = 0.0;      // path length of the platform over that time
  double peak_stop_torque_Nm = 0.0;   // largest drive torque from the first tick of the stop on
  /// Largest distance of the platform outside the workspace box over the run
  /// (RobotParams::limits.workspace_*), and largest arm angle beyond the joint
  /// limits; 0 when it never left.
  double workspace_excursion_mm = 0.0;
  double joint_excursion_rad = 0.0;
  bool limit_touched = false;
  std::string drive_states;           // the drives' states when the run ended, drive 1 first
  std::array<double, 3> final_p_m{};  // the platform's position when the run ended
};

/// The platform speed below which the robot counts as standing still. [m/s]
inline constexpr double kStandstillMps = 1e-3;
/// Disabling the drives (the holding brakes take the robot) faster than this
/// is no controlled stop: the platform is dropped, not stopped. The simulated
/// brakes hold at once, which no real brake does at speed, so a stop that
/// ends on them is judged by the speed they had to take. [m/s]
inline constexpr double kDisableSpeedMps = 0.05;

/// Instants of a run, to place faults (the fault matrix's phases).
struct RunInstants {
  std::uint64_t enabling_tick = 0;     // first tick of the enabling
  std::uint64_t approach_tick = 0;     // first tick of the approach to the motion's start
  std::uint64_t motion_tick = 0;       // first tick of the motion
  std::uint64_t motion_end_tick = 0;   // last tick of the motion (or of the run)
  std::uint64_t peak_speed_tick = 0;   // largest platform speed during the motion
  std::uint64_t peak_torque_tick = 0;  // largest drive torque during the motion
};

struct SimSummary {
  std::string control;                  // "ffpd", "ffpd-vel", "pd"
  double kp_per_s = 0.0, kd = 0.0;      // the control law's gains
  std::string model;                    // "full", "lumped", "massless"
  bool completed = false;               // the motion was flown to its end
  std::string stop_reason;              // why not, if it was not
  bool drives_disabled_at_end = false;  // every drive disabled when the run ended
  double motion_duration_s = 0.0;
  double period_s = 0.0;               // the control period
  double max_position_error_mm = 0.0;  // over the motion, plant truth vs desired
  double rms_position_error_mm = 0.0;
  std::vector<SegmentError> segments;
  double peak_speed_mps = 0.0;
  double peak_accel_g = 0.0;
  std::array<double, 3> peak_torque_Nm{};
  double peak_enabling_torque_Nm =
      0.0;  // largest drive torque while the drives came up and the robot approached the start
  std::array<std::uint64_t, 3> saturated_ticks{};  // drive torque at its limit
  std::array<std::uint64_t, 3> clamped_ticks{};    // velocity reference at its limit
  std::vector<TaskTiming> tasks;
  std::uint64_t overruns = 0;
  std::uint64_t ticks = 0;
  double simulated_s = 0.0;
  double wall_s = 0.0;
  double realtime_factor = 0.0;  // simulated time / wall time
  // Over the CAN bus only (bus == "can"):
  std::string bus = "direct";
  BusReport can{};
  StopReport stop{};
  RunInstants
      instants{};  // mean and busiest cycle's load, frames sent and received, malformed, missed TPDOs, SDO transfers
  // The target mode (run_target_simulation): one outcome a target, in the stream's order.
  std::vector<TargetOutcome> targets;
  std::uint32_t targets_met = 0, targets_rejected = 0, targets_superseded = 0;
  double replan_us_max = 0.0;  // the targets task's longest tick (the planning and validation of one target)
};

/// What a tick of a target-mode run looks like to its source.
struct TickView {
  std::uint64_t tick = 0;
  double sim_time_s = 0.0;     // the simulation's time (tick x period)
  bool ready = false;          // the motion clock runs: the robot was made ready and takes targets
  double motion_time_s = 0.0;  // this tick's time on the motion clock (0 until ready)
  const PlantTruth& truth;     // the simulated robot at the tick's start
};

/// What feeds a target-mode run: the replay of a stream (run_target_simulation's
/// list), or a world that decides targets as it goes (the game's ball, cameras
/// and the firmware's player). Called around every tick, in lock step.
class TargetSource {
 public:
  virtual ~TargetSource() = default;
  /// Once, with the stack assembled and not yet started: e.g. to add tasks to its scheduler.
  virtual Result<void> attach(ControllerStack& stack) {
    (void)stack;
    return {};
  }
  /// Before the controller's tick: feed its inboxes.
  virtual void before_tick(const TickView& view, Controller& controller) = 0;
  /// After the tick (the plant not yet advanced), with the tick's telemetry: read its
  /// decisions (the controller's target events must be drained here); `row` is the tick's log row.
  virtual void after_tick(const TickView& view, const ControllerTelemetry& tm, Controller& controller, LogRow* row) = 0;
  /// True once the run may end: the controller then takes no more targets and comes to rest.
  virtual bool over() const = 0;
  /// The motion time the run needs at most [s] (the run gives up later than that).
  virtual double horizon_s() const = 0;
  /// At the end: its part of the summary.
  virtual void report(SimSummary& summary) { (void)summary; }
};

/// Flies `motion` (validated first: a rejected motion never enables the drives)
/// and fills `summary`, and `log` if asked for.
/// @retval the validation or configuration error; kOk otherwise (check summary.completed)
Result<void> run_simulation(const RobotParams& params, const MotionPath& motion, const SimOptions& options,
                            SimSummary& summary, std::vector<LogRow>* log);

/// The target mode: the robot made ready at `ready_m` (standing there), the
/// stream replayed into the controller's inbox, each target at its t_send on
/// the motion clock; the run ends (finish_targets) 1 s after the last target's
/// arrival or rejection. Fills summary.targets and the counts.
/// @retval the configuration error, or the ready point's; kOk otherwise
Result<void> run_target_simulation(const RobotParams& params, const Vec3& ready_m,
                                   const std::vector<SimTarget>& targets, const SimOptions& options,
                                   SimSummary& summary, std::vector<LogRow>* log);

/// True if `path` is a regular file or does not exist: an output that may be
/// replaced by renaming a temporary file over it (never a symbolic link, a
/// device or a pipe, which are written directly).
/// The target mode fed by `source`: the robot made ready at `ready_m`, then
/// `source` around every tick until it says the run is over.
/// @retval the configuration error, the ready point's, or the source's attach()
Result<void> run_target_simulation(const RobotParams& params, const Vec3& ready_m, TargetSource& source,
                                   const SimOptions& options, SimSummary& summary, std::vector<LogRow>* log);

bool replaceable_file(const std::string& path);

/// Writes `path` through `write` (which prints into the open file): a regular
/// file (or a new one) through a temporary file renamed over it, so that a
/// reader never sees half a file; anything else directly.
/// @retval kIoError  the file cannot be opened, written or renamed (the message names it)
Result<void> write_file_whole(const std::string& path, const std::function<void(FILE*)>& write);

/// Writes the log as CSV (one header line, one row a tick); the error names the file.
/// With `targets`, three columns more at the end: target_id, target_verdict, target_reason.
Result<void> write_log_csv(const std::string& path, const std::vector<LogRow>& log, bool targets = false);

}  // namespace robotenis::host_sim
