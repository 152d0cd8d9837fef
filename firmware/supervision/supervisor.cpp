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
  }
  return "unknown";
}

SupervisorVerdict Supervisor::check_feedback(const DriveFeedback& fb, bool expect_enabled) {
  for (int i = 0; i < kNumArms; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const AxisFeedback& a = fb.axis[k];
    const auto arm = static_cast<std::int16_t>(i + 1);
    switch (a.fault) {
      case DriveFault::kNone: break;
      case DriveFault::kDriveFault: return {StopReason::kDriveFault, arm, static_cast<double>(a.error_code)};
      case DriveFault::kHeartbeatLost: return {StopReason::kHeartbeatLost, arm, 0.0};
      case DriveFault::kFeedbackLost: return {StopReason::kFeedbackLost, arm, 0.0};
      case DriveFault::kBusOff: return {StopReason::kBusOff, 0, 0.0};
      case DriveFault::kConfiguration: return {StopReason::kConfiguration, arm, 0.0};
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

SupervisorVerdict Supervisor::check_tracking(const Vec3& alpha_d_rad, const Vec3& alpha_rad) const {
  for (int i = 0; i < kNumArms; ++i) {
    const auto arm = static_cast<std::int16_t>(i + 1);
    const double err = std::fabs(alpha_d_rad[i] - alpha_rad[i]);
    if (err > limits_.following_error_rad) return {StopReason::kFollowingError, arm, err};
    if (alpha_rad[i] < joint_.joint_min_rad - limits_.joint_margin_rad ||
        alpha_rad[i] > joint_.joint_max_rad + limits_.joint_margin_rad) {
      return {StopReason::kJointLimit, arm, alpha_rad[i]};
    }
  }
  return {};
}

SupervisorVerdict Supervisor::check_enabling(std::uint32_t ticks_enabling) const {
  if (ticks_enabling > limits_.enable_timeout_ticks) {
    return {StopReason::kEnableTimeout, 0, static_cast<double>(ticks_enabling)};
  }
  return {};
}

}  // namespace robotenis
