#include "supervision/supervisor.hpp"

#include <cmath>

namespace robotenis {

const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::kNone: return "none";
    case StopReason::kDriveFault: return "drive fault";
    case StopReason::kHeartbeatLost: return "heartbeat lost";
    case StopReason::kFeedbackLost: return "feedback lost";
    case StopReason::kBusOff: return "bus off";
    case StopReason::kFollowingError: return "following error";
    case StopReason::kJointLimit: return "joint limit";
    case StopReason::kEnableTimeout: return "enable timeout";
    case StopReason::kDriveDisabled: return "drive left operation enabled";
    case StopReason::kConfiguration: return "drive configuration failed";
    case StopReason::kOperatorStop: return "operator stop";
    case StopReason::kStartMismatch: return "robot not at the motion's start";
    case StopReason::kFinished: return "motion finished";
    case StopReason::kKinematics: return "unreachable desired pose";
    case StopReason::kEncoderImplausible: return "implausible encoder";
    case StopReason::kDriveNotFollowing: return "drive not following its reference";
  }
  return "unknown";
}

StopReason stop_reason_of(DriveFault f) {
  switch (f) {
    case DriveFault::kNone: return StopReason::kNone;
    case DriveFault::kDriveFault: return StopReason::kDriveFault;
    case DriveFault::kHeartbeatLost: return StopReason::kHeartbeatLost;
    case DriveFault::kFeedbackLost: return StopReason::kFeedbackLost;
    case DriveFault::kBusOff: return StopReason::kBusOff;
    case DriveFault::kConfiguration: return StopReason::kConfiguration;
  }
  return StopReason::kDriveFault;
}

SupervisorVerdict Supervisor::check_feedback(const DriveFeedback& fb, bool expect_enabled) {
  for (int i = 0; i < kNumArms; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const AxisFeedback& a = fb.axis[k];
    const auto arm = static_cast<std::int16_t>(i + 1);
    if (a.fault != DriveFault::kNone) {
      // A bus-off concerns the whole robot; the drive's own error code says what faulted.
      return {stop_reason_of(a.fault), a.fault == DriveFault::kBusOff ? std::int16_t{0} : arm,
              static_cast<double>(a.error_code)};
    }
    missing_[k] = a.fresh ? 0U : missing_[k] + 1U;
    if (missing_[k] > limits_.feedback_timeout_ticks) {
      return {StopReason::kFeedbackLost, arm, static_cast<double>(missing_[k])};
    }
    if (a.fresh && !std::isfinite(a.position_rad)) return {StopReason::kFeedbackLost, arm, 0.0};
    if (expect_enabled && !a.enabled) return {StopReason::kDriveDisabled, arm, 0.0};
  }
  return {};
}

SupervisorVerdict Supervisor::check_following(const Vec3& alpha_d_rad, const Vec3& alpha_rad) const {
  for (int i = 0; i < kNumArms; ++i) {
    const double err = std::fabs(alpha_d_rad[i] - alpha_rad[i]);
    if (err > limits_.following_error_rad) return {StopReason::kFollowingError, static_cast<std::int16_t>(i + 1), err};
  }
  return {};
}

SupervisorVerdict Supervisor::check_joint_limits(const Vec3& alpha_rad) const {
  for (int i = 0; i < kNumArms; ++i) {
    // Written so that a NaN angle counts as outside.
    const bool inside = alpha_rad[i] >= joint_.joint_min_rad - limits_.joint_margin_rad &&
                        alpha_rad[i] <= joint_.joint_max_rad + limits_.joint_margin_rad;
    if (!inside) return {StopReason::kJointLimit, static_cast<std::int16_t>(i + 1), alpha_rad[i]};
  }
  return {};
}

SupervisorVerdict Supervisor::check_tracking(const Vec3& alpha_d_rad, const Vec3& alpha_rad) const {
  const SupervisorVerdict f = check_following(alpha_d_rad, alpha_rad);
  return f.reason != StopReason::kNone ? f : check_joint_limits(alpha_rad);
}

SupervisorVerdict Supervisor::check_enabling(std::uint32_t ticks_enabling) const {
  if (ticks_enabling > limits_.enable_timeout_ticks) {
    return {StopReason::kEnableTimeout, 0, static_cast<double>(ticks_enabling)};
  }
  return {};
}

}  // namespace robotenis
