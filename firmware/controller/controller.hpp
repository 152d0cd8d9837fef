// The RoboTenis controller: the work of one 1 ms tick, split into the tasks the
// scheduler runs in this fixed order (LinuxCNC's read -> control -> write), each
// a unit of its own that reads and writes only the tick's signals (TickSignals):
//
//   read        FeedbackEstimator   drive feedback -> measured alpha, estimated alpha_dot
//   trajectory  ReferenceGenerator  desired p, p_dot, p_ddot (now, and at the lead instant)
//   dynamics    JointReference      inverse kinematics -> alpha_d, alpha_dot_d -> tau_d
//   control     ControlLaw          the control law -> velocity references
//   write       (the DrivePort)     velocity references and enable -> the drives
//   supervision Sequencer           the modes, feedback health, limits, the stop
//   targets     (TargetPlanner)     the target mode: the inbox popped, the newest target
//                                   planned from the desired state, the decisions pushed
//   telemetry   (a snapshot)        the tick's record (telemetry and counters) into a ring
//
// The Controller itself only owns the units and the signals and registers the
// tasks. Time comes only from the tick index (tick x period), never from a
// clock, so a run is deterministic. Nothing allocates; nothing blocks.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "control/control_law.hpp"
#include "control/drive_model.hpp"
#include "controller/controller_config.hpp"
#include "controller/feedback_estimator.hpp"
#include "controller/joint_reference.hpp"
#include "controller/reference_generator.hpp"
#include "controller/sequencer.hpp"
#include "controller/tick_signals.hpp"
#include "core/status.hpp"
#include "drive/drive_port.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"
#include "planning/target.hpp"
#include "planning/target_planner.hpp"
#include "scheduler/scheduler.hpp"
#include "supervision/supervisor.hpp"
#include "telemetry/telemetry_ring.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

/// What one tick computed, for telemetry and logs.
struct ControllerTelemetry {
  std::uint64_t tick = 0;
  double motion_time_s = 0.0;  // time along the motion (0 before it starts)
  ControllerState state = ControllerState::kIdle;
  SequencerMode mode = SequencerMode::kIdle;
  StopPhase stop_phase = StopPhase::kNone;
  StopReason stop_reason = StopReason::kNone;
  std::int16_t stop_arm = 0;
  int segment = 0;            // 1-based segment being flown, 0 outside the motion
  CartesianSample desired{};  // at the tick's own instant
  Vec3 alpha_d_rad = Vec3::Zero();
  Vec3 alpha_dot_d_rad_s = Vec3::Zero();  // feed-forward rate (at the lead instant)
  Vec3 tau_d_Nm = Vec3::Zero();           // feed-forward torque (at the lead instant)
  Vec3 alpha_rad = Vec3::Zero();          // measured
  Vec3 alpha_dot_rad_s = Vec3::Zero();    // estimated
  Vec3 velocity_ref_rad_s = Vec3::Zero();
  bool enable = false;
};

/// One tick as the telemetry task publishes it.
struct TelemetryRecord {
  ControllerTelemetry telemetry{};
  ControllerCounters counters{};
};

/// Records the telemetry ring holds. A board defines it for its RAM: a
/// microcontroller whose consumer drains every tick needs a few (the MCU build
/// sets 16); a Linux process whose logger may be late by ms keeps 256, a
/// quarter of a second. A consumer that drains less often loses the newest (counted).
#ifndef ROBOTENIS_TELEMETRY_RECORDS
#define ROBOTENIS_TELEMETRY_RECORDS 256
#endif
inline constexpr std::size_t kTelemetryRecords = ROBOTENIS_TELEMETRY_RECORDS;
using TelemetryBuffer = TelemetryRing<TelemetryRecord, kTelemetryRecords>;

class Controller {
 public:
  Controller() = default;

  /// @retval kInvalidArgument  bad parameters or gains (`what` says which)
  Result<void> configure(const RobotParams& params, const ControllerConfig& config, DrivePort& drives);

  /// The motion to fly; it must outlive the run. Validated here (validate_path):
  /// a rejected motion is never started, and the drives are never enabled for it.
  /// @retval the validation error (segment and reason), or kNotReady if running
  Result<void> load_motion(const MotionPath& motion);

  /// Enables the drives and flies the loaded motion once they are enabled.
  /// @retval kNotReady  not configured, no motion, or not idle
  Status start();
  /// The target mode: enables the drives, approaches `ready_m`, holds there,
  /// then takes targets from target_inbox() every tick (the motion clock,
  /// motion_time_s(), is 0 at the first tick of holding there ready). Each
  /// target is planned from the desired state of the next tick and validated
  /// (TargetPlanner); its decision goes to target_events(); an accepted one
  /// shapes the command of the next tick. It ends with request_stop() as any
  /// run does, or with finish_targets().
  /// @retval kNotReady  not configured, or not idle
  /// @retval the ready point's error (outside the workspace, no kinematics, past a joint limit)
  Result<void> start_targets(const Vec3& ready_m);
  /// The target mode: take no more targets, and be done once the plan in force has come to rest.
  void finish_targets();
  /// Brings the robot to a controlled stop (from any active state).
  void request_stop(StopReason reason);
  /// After a stop: resets the drives' faults, enables them again holding where
  /// the robot stands and flies the loaded motion again from an approach to its
  /// start (Sequencer::request_reset, which says when it is refused).
  Result<void> reset();
  const ResetReport& reset_report() const { return sequencer_.reset_report(); }

  /// Adds the seven tasks, in order, to `scheduler` (every tick).
  /// @retval the scheduler's error if the table is full or started
  Status add_tasks(Scheduler& scheduler);

  // The tasks (public so that tests and other loops can call them directly).
  Status task_read(const TickContext& tick);
  Status task_trajectory(const TickContext& tick);
  Status task_dynamics(const TickContext& tick);
  Status task_control(const TickContext& tick);
  Status task_write(const TickContext& tick);
  Status task_supervision(const TickContext& tick);
  Status task_targets(const TickContext& tick);
  Status task_telemetry(const TickContext& tick);

  /// The sequencer's state (not the telemetry's).
  ControllerState state() const { return sequencer_.state(); }
  SequencerMode mode() const { return sequencer_.mode(); }
  /// True once the run is over: the motion done, or the robot stopped.
  bool finished() const { return state() == ControllerState::kDone || state() == ControllerState::kStopped; }
  /// The last tick's snapshot.
  const ControllerTelemetry& telemetry() const { return snapshot_.telemetry; }
  const ControllerCounters& counters() const { return snapshot_.counters; }
  /// The tick's signals as the last task left them (for tests and tools).
  const TickSignals& signals() const { return pins_; }
  const MotionPath* motion() const { return motion_; }
  /// The motion clock of the last tick [s] (in the target mode: from the first tick ready).
  double motion_time_s() const { return pins_.motion_time_s; }
  /// The target mode's planner (its plan in force).
  const TargetPlanner& target_planner() const { return planner_; }
  /// The records of the telemetry task, oldest first; drain with pop().
  TelemetryBuffer& telemetry_buffer() { return telemetry_buffer_; }
  /// Run-time targets in (one producer: the receiver) and the decisions on them
  /// out (one consumer: whoever answers the sender); the tick is the other side of both.
  TargetInbox& target_inbox() { return target_inbox_; }
  TargetEventQueue& target_events() { return target_events_; }

 private:
  RobotParams params_{};
  DrivePort* drives_ = nullptr;
  const MotionPath* motion_ = nullptr;
  bool configured_ = false;

  TickSignals pins_{};
  FeedbackEstimator estimator_{};
  ReferenceGenerator trajectory_{};
  JointReference dynamics_{};
  ControlLaw law_{};
  DriveIntegral drive_integral_{};
  GearCompliance gear_{};
  Sequencer sequencer_{};
  TelemetryRecord snapshot_{};
  TelemetryBuffer telemetry_buffer_{};
  TargetInbox target_inbox_{};
  TargetEventQueue target_events_{};

  // The target mode.
  struct Pending {
    bool active = false;  // accepted, not yet arrived
    std::uint32_t id = 0;
    double t_arrive_s = 0.0;
  };
  void decide(std::uint32_t id, TargetVerdict verdict, TargetRejection reason);
  void take_target(const TargetRequest& target);
  double torque_margin_ = kDefaultTorqueMargin;  // ControllerConfig::torque_margin, for load_motion
  TargetPlanner planner_{};
  Vec3 ready_ = Vec3::Zero();
  bool finishing_targets_ = false;
  Pending pending_{};
};

}  // namespace robotenis
