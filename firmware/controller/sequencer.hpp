// The supervision task: the controller's state machine. It owns the mode
//
//   idle -> enabling -> approach -> holding -> motion -> done
//      \________\__________\__________\_________\_______\__-> stopping -> stopped
//
// checks the feedback, the following error and the joint limits, plans the
// reference the trajectory task is to produce (ReferencePlan) and tells the
// control task what to send (DriveOutput). Its decisions take effect from the
// next tick (it runs after the write).
//
// The stop: from the approach or the motion, a deceleration along the path being
// flown (PathStop), closed loop; from holding or done, the pose held. A
// following error or a desired pose without inverse kinematics stops closed
// loop from the measured state instead (a StopRamp re-anchored at the forward
// kinematics of the measured angles and rates, its deceleration raised where
// the workspace box is near: StopPlanner); without a usable measurement, and
// on a measured joint-limit breach during a stop, it brakes (every reference
// zero) until the arms are still. A drive fault, or a drive that leaves
// Operation Enabled, leaves its arm to its holding brake while the other
// drives decelerate along the path; an implausible encoder (FeedbackEstimator
// carries its arm at the desired rate) and a drive that does not follow its
// reference stop along the path too. At rest, once the arms are
// still, the drives are disabled. While the drives come up (not every one
// enabled yet) a stop disables them at once: none may come up then. Every
// tick from start() on, the measured angles are checked against the box and
// the joint limits (ExcursionMonitor) into the counters.
//
// Reads:  tick, feedback, alpha_rad, alpha_dot_rad_s, all_measured, have_feedback,
//         alpha_d_rad, kinematics_ok, kinematics_arm, path_time_s, motion_time_s,
//         path_at_rest, enable.
// Writes: mode, stop_phase, state, plan, drive_output, following_path, stop_reason, stop_arm,
//         counters (the excursion and the stop's).
#pragma once

#include <array>
#include <cstdint>

#include "controller/controller_config.hpp"
#include "controller/stop_planner.hpp"
#include "controller/tick_signals.hpp"
#include "kinematics/kinematics.hpp"
#include "supervision/excursion_monitor.hpp"
#include "supervision/supervisor.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

/// Where the recovery after a stop stands (Sequencer::request_reset()).
enum class ResetState : std::uint8_t {
  kNone,       // no reset asked since the last stop
  kResetting,  // drives disabled, their faults being reset
  kRecovered,  // every fault cleared; the drives are being enabled again
  kFailed,     // a fault did not clear in time (ResetReport says which)
};

const char* to_string(ResetState s);

/// The last reset's outcome, for telemetry and the operator's reply.
struct ResetReport {
  ResetState state = ResetState::kNone;
  std::int16_t arm = 0;                  // kFailed: the first drive (1..3) whose fault stayed, 0 for the bus
  DriveFault fault = DriveFault::kNone;  // kFailed: that fault
  std::uint32_t ticks = 0;               // ticks the reset took (kRecovered, kFailed)
  std::uint32_t resets = 0;              // resets that recovered, since configuration
};

/// A fault reset lasts at most this long; a fault that still holds then stays.
inline constexpr double kResetTimeout_s = 1.0;
/// Every drive free of faults for this many consecutive ticks: the reset is done.
inline constexpr std::uint32_t kResetCleanTicks = 20;
/// Points along the approach, from where the robot stands, checked before a reset is taken.
inline constexpr int kApproachCheckPoints = 32;

class Sequencer {
 public:
  Sequencer() = default;
  Sequencer(const RobotParams& params, const ControllerConfig& config);

  void set_motion(const MotionPath* motion) { motion_ = motion; }
  /// @retval kNotReady  no motion, or not idle
  Status request_start();
  /// The target mode: enable, approach `ready_m`, hold, then fly the target
  /// plans the controller hands over (set_target_path) until finish_targets().
  /// @retval kNotReady  not idle
  Status request_start_targets(const Vec3& ready_m);
  /// Target mode, flying: the plan `path` from `start_tick` on (ignored in any other mode, or stopping).
  void set_target_path(const MotionPath* path, std::uint64_t start_tick, TickSignals& pins);
  /// Target mode: done once the plan in force has come to rest.
  void finish_targets() { finish_targets_ = true; }
  bool targets() const { return targets_; }
  /// Brings the robot to a controlled stop from any active mode; the first reason stands.
  void request_stop(StopReason reason, std::int16_t arm, TickSignals& pins);

  /// Recovery after a stop, without a restart: from kStopped only (drives
  /// disabled). The drives' faults are reset (TickSignals::fault_reset, for at
  /// most kResetTimeout_s, until every drive is free of faults for
  /// kResetCleanTicks); then the drives are enabled again holding where the
  /// robot stands, and the loaded motion is flown again from an approach to its
  /// start. Allocation-free. Refused, with the reason in the error, while the
  /// robot is not stopped (moving, or a reset already running), without a
  /// motion, while a drive with a fault has sent no feedback for longer than
  /// the feedback-loss threshold (a bus still off, a drive silent), or when the straight approach from where the robot
  /// stands leaves the workspace. A fault that does not clear ends the reset in ResetState::kFailed, still stopped.
  /// @retval kNotReady  not stopped, a reset running, or no motion
  /// @retval kUnavailable  a faulted drive is silent (`arm`: 1..3, 0 for the bus)
  /// @retval kOutsideWorkspace  no straight approach
  Result<void> request_reset(const TickSignals& pins);
  const ResetReport& reset_report() const { return reset_; }

  /// The supervision task.
  void update(TickSignals& pins);

  SequencerMode mode() const { return mode_; }
  StopPhase stop_phase() const { return phase_; }
  ControllerState state() const;
  StopReason stop_reason() const { return reason_; }
  std::int16_t stop_arm() const { return arm_; }

 private:
  bool active() const;
  bool check(const SupervisorVerdict& v, TickSignals& pins);
  void enter(SequencerMode m);
  void hold_at(Vec3 p_m);  // by value: p_m may point into plan_
  void on_idle(TickSignals& pins, const SupervisorVerdict& feedback);
  void on_enabling(TickSignals& pins);
  void on_approach(TickSignals& pins);
  void on_holding(TickSignals& pins);
  void on_motion(TickSignals& pins);
  void on_stopping(TickSignals& pins);
  void on_stopped(TickSignals& pins);
  void note_feedback(const TickSignals& pins);
  void finish_reset(TickSignals& pins, const Vec3& p_m);
  Result<void> check_approach(const Vec3& from_m) const;
  bool reanchor(TickSignals& pins);
  void supervise_excursion(TickSignals& pins);
  void publish(TickSignals& pins) const;
  double elapsed_s() const { return static_cast<double>(mode_ticks_) * period_; }
  /// Where the robot is brought before it flies: the motion's start, or the ready point.
  Vec3 start_point() const;

  ControllerConfig config_{};
  DeltaKinematics kin_{RobotParams{}};
  Supervisor supervisor_{};
  StopPlanner planner_{};
  ExcursionMonitor monitor_{};
  double period_ = 0.0;
  const MotionPath* motion_ = nullptr;
  SequencerMode mode_ = SequencerMode::kIdle;
  StopPhase phase_ = StopPhase::kNone;
  ReferencePlan plan_{};
  StopReason reason_ = StopReason::kNone;
  std::int16_t arm_ = 0;
  bool start_requested_ = false;
  bool targets_ = false;               // the target mode (request_start_targets)
  bool finish_targets_ = false;        // ... told to finish
  Vec3 ready_ = Vec3::Zero();          // ... its ready point
  std::uint32_t mode_ticks_ = 0;       // ticks in the current mode (or stop phase)
  std::uint32_t idle_wait_ticks_ = 0;  // ticks since start() without usable feedback
  std::uint32_t enabling_ticks_ = 0;   // ticks spent bringing the drives up
  ResetReport reset_{};
  std::uint32_t reset_ticks_ = 0;                       // ticks of the running reset
  std::uint32_t clean_ticks_ = 0;                       // consecutive ticks of it without any fault
  std::array<std::uint32_t, kNumArms> silent_ticks_{};  // consecutive ticks without fresh feedback, per drive
};

}  // namespace robotenis
