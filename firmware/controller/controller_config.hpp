// The controller's configuration: gains, timings and the gentle limits of the
// moves it makes by itself (the approach to the motion's start, the stop).
#pragma once

#include "control/control_law.hpp"
#include "control/loop_stability.hpp"
#include "core/status.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "planning/target_planner.hpp"
#include "supervision/supervisor.hpp"

namespace robotenis {

// The defaults (see the fields below for what each means and why).
inline constexpr double kDefaultFeedforwardLeadPeriods = 1.5;
inline constexpr double kDefaultSettle_s = 0.1;
inline constexpr double kDefaultEnableSettle_s = 0.05;
inline constexpr double kDefaultStopDecel_m_s2 = 50.0;
inline constexpr double kDefaultStopSettle_s = 0.05;
inline constexpr double kDefaultStopSettleRate_rad_s = 0.02;
inline constexpr double kDefaultApproachTolerance_m = 0.010;
inline constexpr double kDefaultApproachSpeed_m_s = 0.05;
inline constexpr double kDefaultApproachAccel_m_s2 = 0.5;
inline constexpr double kDefaultStartTimeout_s = 1.0;
inline constexpr double kDefaultStartTolerance_m = 0.002;
inline constexpr double kDefaultWorkspaceMargin_m = 0.020;
inline constexpr double kDefaultBrakeTimeout_s = 0.5;

struct ControllerConfig {
  ControlGains gains{};
  /// What the gains must stand: configure() refuses gains whose linearised
  /// loop is not stable over this inertia range and gain margin.
  LoopRobustness loop_robustness{};
  /// false only to measure the stability boundary itself in the simulation
  /// (tests/test_stop_sim.cpp): the gains are then taken as they are.
  bool refuse_unstable_gains = true;
  DynamicsModel model = DynamicsModel::kFull;
  /// load_motion() refuses a motion that needs more than this share of the drives' torque limit
  /// (validate_path, with the controller's own model: a model robot's masses, identified say).
  double torque_margin = kDefaultTorqueMargin;
  /// The feed-forward is computed for the instant its command acts: one tick of
  /// transport delay plus half a tick of zero-order hold, in control periods.
  /// 0 computes it for the tick's own instant.
  double feedforward_lead_periods = kDefaultFeedforwardLeadPeriods;
  /// Hold after the motion's end before reporting kDone.
  double settle_s = kDefaultSettle_s;
  /// Hold at the motion's start, after the approach, so that the enabling
  /// transient has died out before the motion starts.
  double enable_settle_s = kDefaultEnableSettle_s;
  /// Deceleration along the path in a controlled stop [m/s^2]: from 4 m/s the
  /// robot stops within (4 m/s)^2 / (2 x 50 m/s^2) = 160 mm and 80 ms, at about
  /// the torques of the motion itself.
  double stop_decel_m_s2 = kDefaultStopDecel_m_s2;
  /// At rest after a stop, the drives are disabled once every arm is slower
  /// than stop_settle_rate_rad_s, or after stop_settle_s at the latest.
  double stop_settle_s = kDefaultStopSettle_s;
  double stop_settle_rate_rad_s = kDefaultStopSettleRate_rad_s;
  /// Every stop is to end within the workspace box widened by this [m]. 20 mm
  /// is the following-error limit at the tool (0.05 rad x ~0.4 m): a robot
  /// that tracks within its limit may be that far off a path inside the box
  /// when the stop begins. A stop re-anchored at the measured state plans to
  /// end within half of it (StopPlanner); the run's supervision reports a
  /// limit touched beyond it (ControllerCounters::limit_touched).
  double workspace_margin_m = kDefaultWorkspaceMargin_m;
  /// An open-loop brake (every reference zero) lasts until the arms are still
  /// (stop_settle_rate_rad_s) or this long at most, then the drives are disabled.
  double brake_timeout_s = kDefaultBrakeTimeout_s;
  /// Before the drives are enabled the robot must stand within this of the
  /// motion's first point (free arms sag while the drives come up); otherwise
  /// the drives are never enabled. Enabled, the controller first holds where
  /// the robot stands, then moves it to the point along a straight segment
  /// under approach_speed_m_s and approach_accel_m_s2.
  double approach_tolerance_m = kDefaultApproachTolerance_m;
  double approach_speed_m_s = kDefaultApproachSpeed_m_s;
  double approach_accel_m_s2 = kDefaultApproachAccel_m_s2;
  /// After start(), the drives must report feedback within this, or the start
  /// is abandoned (kFeedbackLost) without enabling anything.
  double start_timeout_s = kDefaultStartTimeout_s;
  /// After the enable settle time it must stand within this to start.
  double start_tolerance_m = kDefaultStartTolerance_m;
  SupervisorLimits supervision{};
  /// The target mode (Controller::start_targets): the limits a target plan
  /// keeps, the minimum lead and the horizon of a target.
  TargetPlannerConfig targets{};
};

/// @retval kInvalidArgument  a field out of its domain (`what` says which)
Result<void> validate(const ControllerConfig& config);

/// The default configuration with the robot's own gains (its file's [control] kp_per_s, kd):
/// where every program starts before its options.
inline ControllerConfig controller_config_for(const RobotParams& robot) {
  ControllerConfig c;
  c.gains.kp_per_s = robot.control_kp_per_s;
  c.gains.kd = robot.control_kd;
  return c;
}

}  // namespace robotenis
