// The RoboTenis controller: the work of one 1 ms tick, split into the tasks the
// scheduler runs in this fixed order (LinuxCNC's read -> control -> write):
//
//   read        drive feedback -> measured alpha, estimated alpha_dot
//   trajectory  desired p, p_dot, p_ddot (now, and one fieldbus delay ahead)
//   dynamics    inverse kinematics -> alpha_d, alpha_dot_d, alpha_ddot_d -> tau_d
//   control     the control law -> velocity references
//   write       velocity references and enable -> the drives
//   supervision feedback health, following error, limits -> controlled stop
//   telemetry   the tick's record (telemetry and counters) into a ring
//
// Time comes only from the tick index (tick x period), never from a clock, so a
// run is deterministic. Nothing allocates; nothing blocks.
#pragma once

#include <array>
#include <cstdint>

#include "control/control_law.hpp"
#include "core/status.hpp"
#include "drive/drive_port.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"
#include "scheduler/scheduler.hpp"
#include "supervision/supervisor.hpp"
#include "telemetry/telemetry_ring.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

enum class ControllerState : std::uint8_t {
  kIdle,      // drives disabled, no motion started
  kEnabling,  // drives being enabled, holding the current pose
  kRunning,   // following the motion
  kDone,      // motion finished, holding its last point
  kStopping,  // controlled stop: velocity references ramp to zero
  kStopped,   // drives disabled after a stop
};

const char* to_string(ControllerState s);


struct ControllerConfig {
  ControlGains gains{};
  DynamicsModel model = DynamicsModel::kFull;
  /// The feed-forward is computed for the instant its command acts: one tick of
  /// transport delay plus half a tick of zero-order hold, in control periods.
  /// 0 computes it for the tick's own instant.
  double feedforward_lead_periods = 1.5;
  /// Hold after the motion's end before reporting kDone.
  double settle_s = 0.1;
  /// Hold after the drives report enabled, before the motion starts, so the
  /// enabling transient has died out.
  double enable_settle_s = 0.05;
  /// Deceleration of the velocity references in a controlled stop.
  double stop_decel_rad_s2 = 100.0;
  /// Before the drives are enabled the robot must stand within this of the
  /// motion's first point (free arms sag while the drives come up); otherwise
  /// the drives are never enabled. Enabled, the controller first holds where
  /// the robot stands, then moves it to the point at approach_rate_rad_s.
  double approach_tolerance_m = 0.010;
  double approach_rate_rad_s = 0.2;
  /// After start(), the drives must report feedback within this, or the start
  /// is abandoned (kFeedbackLost) without enabling anything.
  double start_timeout_s = 1.0;
  /// After the enable settle time it must stand within this to start.
  double start_tolerance_m = 0.002;
  SupervisorLimits supervision{};
};

/// What one tick computed, for telemetry and logs.
struct ControllerTelemetry {
  std::uint64_t tick = 0;
  double motion_time_s = 0.0;  // time along the motion (0 before it starts)
  ControllerState state = ControllerState::kIdle;
  StopReason stop_reason = StopReason::kNone;
  std::int16_t stop_arm = 0;
  int segment = 0;             // 1-based segment being flown, 0 outside the motion
  CartesianSample desired{};   // at the tick's own instant
  Vec3 alpha_d_rad = Vec3::Zero();
  Vec3 alpha_dot_d_rad_s = Vec3::Zero();  // feed-forward rate (at the lead instant)
  Vec3 tau_d_Nm = Vec3::Zero();  // feed-forward torque (at the lead instant)
  Vec3 alpha_rad = Vec3::Zero();  // measured
  Vec3 alpha_dot_rad_s = Vec3::Zero();  // estimated
  Vec3 velocity_ref_rad_s = Vec3::Zero();
  bool enable = false;
};

struct ControllerCounters {
  std::array<std::uint64_t, kNumArms> clamped_ticks{};  // reference hit the velocity limit
  std::uint64_t stale_feedback = 0;    // axis-ticks without fresh feedback
  std::uint64_t kinematics_failures = 0;
  std::uint64_t dynamics_failures = 0;
  std::uint64_t write_failures = 0;
};

/// One tick as the telemetry task publishes it.
struct TelemetryRecord {
  ControllerTelemetry telemetry{};
  ControllerCounters counters{};
};

/// A quarter of a second of ticks; a consumer that drains less often loses the newest (counted).
using TelemetryBuffer = TelemetryRing<TelemetryRecord, 256>;

class Controller {
 public:
  Controller() = default;

  /// @retval kInvalidArgument  bad parameters or gains (`what` says which)
  Result<void> configure(const RobotParams& params, const ControllerConfig& config, DrivePort& drives);

  /// The motion to fly; it must outlive the run. Validated here (validate_motion):
  /// a rejected motion is never started, and the drives are never enabled for it.
  /// @retval the validation error (segment and reason), or kNotReady if running
  Result<void> load_motion(const Motion& motion);

  /// Enables the drives and flies the loaded motion once they are enabled.
  /// @retval kNotReady  not configured, no motion, or not idle
  Status start();
  /// Brings the robot to a controlled stop (from any active state).
  void request_stop(StopReason reason);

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
  Status task_telemetry(const TickContext& tick);

  ControllerState state() const { return telemetry_.state; }
  /// True once the run is over: the motion done, or the robot stopped.
  bool finished() const { return state() == ControllerState::kDone || state() == ControllerState::kStopped; }
  const ControllerTelemetry& telemetry() const { return telemetry_; }
  const ControllerCounters& counters() const { return counters_; }
  const Motion* motion() const { return motion_; }
  /// The records of the telemetry task, oldest first; drain with pop().
  TelemetryBuffer& telemetry_buffer() { return telemetry_buffer_; }

 private:
  void enter_stop(StopReason reason, std::int16_t arm);
  double period_s() const { return params_.control_period_s; }

  RobotParams params_{};
  ControllerConfig config_{};
  DeltaKinematics kin_{RobotParams{}};
  InverseDynamics dyn_{RobotParams{}, DynamicsModel::kFull};
  ControlLaw law_{};
  Supervisor supervisor_{};
  DrivePort* drives_ = nullptr;
  const Motion* motion_ = nullptr;
  bool configured_ = false;

  ControllerTelemetry telemetry_{};
  TelemetryBuffer telemetry_buffer_{};
  CartesianSample lead_sample_{};  // desired motion at the feed-forward instant
  Vec3 alpha_dot_d_at_estimate_ = Vec3::Zero();  // desired rate at the rate estimate's instant
  Vec3 rate_over_next_tick_ = Vec3::Zero();      // desired mean rate over the coming tick
  ControllerCounters counters_{};
  DriveFeedback feedback_{};
  Vec3 last_fresh_alpha_rad_ = Vec3::Zero();  // the last sample of each axis
  std::array<std::uint32_t, kNumArms> ticks_since_fresh_{};
  bool have_previous_ = false;  // every axis has been sampled at least once
  Vec3 hold_alpha_rad_ = Vec3::Zero();  // pose held while enabling (the motion's start) / done (its end)
  Vec3 hold_tau_Nm_ = Vec3::Zero();     // static torque at that pose
  Vec3 hold_rate_rad_s_ = Vec3::Zero();  // rate of the held pose while approaching the start
  std::uint64_t start_tick_ = 0;        // tick at which the motion time is 0
  std::uint32_t enabling_ticks_ = 0;
  std::uint32_t enabled_ticks_ = 0;  // consecutive ticks with every drive enabled
  std::uint32_t idle_wait_ticks_ = 0;  // ticks since start() without usable feedback
  Vec3 approach_from_rad_ = Vec3::Zero();  // where the robot stood when every drive was enabled
  Vec3 approach_to_rad_ = Vec3::Zero();    // the motion's first point
  std::uint32_t approach_ticks_ = 0;       // length of the move between them
  int segment_hint_ = 0;                   // the segment of the last tick (constant-time lookup)
  bool start_requested_ = false;
};

}  // namespace robotenis
