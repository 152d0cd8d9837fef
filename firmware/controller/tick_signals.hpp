// The tick's signals (the "pins", in the sense of LinuxCNC HAL): every value that
// passes from one task of the controller to another, in one plain struct. Each
// task reads and writes only these (plus the state of its own unit), so that a
// reader sees every task's inputs and outputs, and a task could run at another
// divisor. Who writes what, in the order the tasks run:
//
//   read        feedback, alpha_rad, alpha_dot_rad_s, all_measured, have_feedback, feedback_verdict
//   trajectory  reference_valid, desired, lead, path_time_s, motion_time_s, segment,
//               path_speed_m_s, path_at_rest
//   dynamics    alpha_d_rad, alpha_dot_d_rad_s, alpha_dot_d_at_estimate_rad_s,
//               rate_over_next_tick_rad_s, tau_d_Nm, kinematics_ok, kinematics_arm
//   control     velocity_ref_rad_s, clamped, enable
//   write       (the drives)
//   supervision mode, stop_phase, state, plan, drive_output, following_path,
//               stop_reason, stop_arm (read by the next tick's tasks)
//   telemetry   (a snapshot of all of it)
//
// `counters` is written by every task, each its own counter.
#pragma once

#include <array>
#include <cstdint>

#include "drive/drive_port.hpp"
#include "kinematics/kinematics.hpp"
#include "supervision/supervisor.hpp"
#include "trajectory/path_stop.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

/// The controller's state as its users see it (the sequencer's mode, coarser).
enum class ControllerState : std::uint8_t {
  kIdle,      // drives disabled, no motion started
  kEnabling,  // drives being enabled, holding, approaching the motion's start
  kRunning,   // following the motion
  kDone,      // motion finished, holding its last point
  kStopping,  // controlled stop: decelerating along the path, then disabling
  kStopped,   // drives disabled after a stop
};

const char* to_string(ControllerState s);

/// The sequencer's modes.
enum class SequencerMode : std::uint8_t {
  kIdle,      // drives disabled; waiting for start()
  kEnabling,  // drives coming up; holding where the robot stands
  kApproach,  // every drive enabled; a segment from where it stands to the motion's start
  kHolding,   // at the motion's start, letting the enabling transient die out
  kMotion,    // flying the motion
  kDone,      // holding the motion's last point
  kStopping,  // see StopPhase
  kStopped,   // drives disabled after a stop
};

const char* to_string(SequencerMode m);

/// The phases of a stop.
enum class StopPhase : std::uint8_t {
  kNone,
  kPath,     // decelerating along the path being flown, or along a ramp re-anchored at
             // the measured state (ReferenceKind::kRamp), or holding the pose held
  kSettle,   // at rest, closed loop, until the arms are still
  kBrake,    // every velocity reference zero, drives enabled (their loops brake) until still
  kDisable,  // drives being disabled
};

/// What the trajectory task is to produce.
enum class ReferenceKind : std::uint8_t {
  kNone,      // no reference (drives disabled)
  kHold,      // rest at hold_p_m
  kApproach,  // the segment `approach`, path time 0 at start_tick
  kMotion,    // the loaded motion, path time 0 at start_tick
  kRamp,      // the stop `ramp` from the measured state, time 0 at start_tick
  kTargets,   // the target plan `path`, its time 0 at start_tick, the motion clock's at origin_tick
};

/// What the control task is to send.
enum class DriveOutput : std::uint8_t {
  kDisabled,    // references zero, drives disabled
  kClosedLoop,  // the control law's references, drives enabled
  kBrake,       // references zero, drives enabled
};

/// The reference the sequencer asks of the trajectory task.
struct ReferencePlan {
  ReferenceKind kind = ReferenceKind::kNone;
  Vec3 hold_p_m = Vec3::Zero();
  Segment approach{};
  StopRamp ramp{};
  std::uint64_t start_tick = 0;
  /// kTargets: the plan in force (the target planner's) and the tick of motion time 0.
  const MotionPath* path = nullptr;
  std::uint64_t origin_tick = 0;
  /// Decelerate along the path to rest (a hold is at rest already).
  bool stop = false;
};

struct ControllerCounters {
  std::array<std::uint64_t, kNumArms> clamped_ticks{};  // reference hit the velocity limit
  std::uint64_t stale_feedback = 0;                     // axis-ticks without fresh feedback
  std::uint64_t kinematics_failures = 0;
  std::uint64_t dynamics_failures = 0;
  std::uint64_t write_failures = 0;
  // The supervision of the run from the measured angles (forward kinematics),
  // from start() on: how far the platform went outside the workspace box and
  // the arms beyond their joint limits (0 if never) ...
  double max_workspace_excursion_m = 0.0;
  double max_joint_excursion_rad = 0.0;
  /// ... and whether that touched a limit: the box widened by the workspace
  /// margin (ControllerConfig::workspace_margin_m), or a joint limit itself.
  bool limit_touched = false;
  /// Ticks without a forward kinematics of the measured angles while supervised.
  std::uint64_t excursion_unknown_ticks = 0;
  /// A stop whose deceleration needed to stay within the box + margin was more
  /// than the drives' torque allows (it was planned at the allowed one), or
  /// a stop that no drive could follow (a drive fault, the bus off).
  bool stop_may_leave_workspace = false;
  double stop_decel_m_s2 = 0.0;  // the deceleration of the last re-anchored stop
};

struct TickSignals {
  std::uint64_t tick = 0;
  std::uint64_t tick_time_us = 0;  // the clock at the tick's start (a late tick shows in it, not in `tick`)

  // read: the drives' feedback and the joint state estimated from it.
  DriveFeedback feedback{};
  Vec3 alpha_rad = Vec3::Zero();        // measured (carried on over a missing sample)
  Vec3 alpha_dot_rad_s = Vec3::Zero();  // estimated: mean rate over the last tick
  bool all_measured = false;            // every axis sampled fresh this tick
  bool have_feedback = false;           // every axis sampled at least once
  // An implausible encoder, a drive not following its reference (FeedbackPlausibility).
  SupervisorVerdict feedback_verdict{};

  // trajectory: the desired Cartesian motion.
  bool reference_valid = false;  // false: no reference (kNone)
  CartesianSample desired{};     // at the tick's own instant
  CartesianSample lead{};        // at the feed-forward lead instant
  double path_time_s = 0.0;      // time along the path being flown
  double motion_time_s = 0.0;    // time along the motion (0 outside it)
  int segment = 0;               // 1-based motion segment being flown, 0 outside the motion
  double path_speed_m_s = 0.0;   // |desired velocity|
  bool path_at_rest = true;      // a hold, or a stop that has come to rest

  // dynamics: the desired joint motion and its torque.
  Vec3 alpha_d_rad = Vec3::Zero();
  Vec3 alpha_dot_d_rad_s = Vec3::Zero();              // feed-forward rate (at the lead instant)
  Vec3 alpha_dot_d_at_estimate_rad_s = Vec3::Zero();  // desired rate at the rate estimate's instant
  Vec3 rate_over_next_tick_rad_s = Vec3::Zero();      // desired mean rate over the coming tick
  Vec3 tau_d_Nm = Vec3::Zero();                       // feed-forward torque (at the lead instant)
  bool kinematics_ok = true;
  std::int16_t kinematics_arm = 0;

  // control: what goes to the drives.
  Vec3 velocity_ref_rad_s = Vec3::Zero();
  std::array<bool, kNumArms> clamped{};
  bool enable = false;

  // supervision (the sequencer): read by the next tick's tasks.
  SequencerMode mode = SequencerMode::kIdle;
  StopPhase stop_phase = StopPhase::kNone;
  ControllerState state = ControllerState::kIdle;
  ReferencePlan plan{};
  DriveOutput drive_output = DriveOutput::kDisabled;
  bool following_path = false;  // closed loop on a reference (a hold, the approach, the motion, the stop)
  StopReason stop_reason = StopReason::kNone;
  std::int16_t stop_arm = 0;
  bool fault_reset = false;  // drives disabled, their faults being reset (Sequencer::request_reset)

  ControllerCounters counters{};
};

}  // namespace robotenis
