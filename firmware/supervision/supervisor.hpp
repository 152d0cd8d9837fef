// Supervision of the running robot: every tick it looks at the drives'
// feedback and the controller's state and decides whether the robot must be
// brought to a controlled stop, and why. Pure logic; the controller acts on it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "drive/drive_port.hpp"
#include "kinematics/kinematics.hpp"

namespace robotenis {

enum class StopReason : std::uint8_t {
  kNone = 0,
  kDriveFault,          // a drive reports a fault or sent an EMCY
  kHeartbeatLost,       // a drive's heartbeat stopped
  kFeedbackLost,        // position feedback missing for too many ticks
  kBusOff,              // the CAN bus went off
  kFollowingError,      // |alpha_d - alpha| above the limit
  kJointLimit,          // a measured angle beyond the joint limits (with margin)
  kEnableTimeout,       // the drives did not reach Operation Enabled in time
  kDriveDisabled,       // a drive left Operation Enabled while running
  kConfiguration,       // drive configuration failed
  kOperatorStop,        // stop requested (signal, command)
  kStartMismatch,       // the robot does not stand at the motion's first point
  kFinished,            // the motion is done; the run ends with a controlled stop
  kKinematics,          // the desired pose has no inverse kinematics (unreachable)
  kEncoderImplausible,  // a drive's position jumped beyond its rate, or stayed still while it had to move
  kDriveNotFollowing,   // a drive's velocity missed its reference beyond its torque rating (torque lost, saturated)
};
/// The number of stop reasons (for tables indexed by reason).
inline constexpr std::size_t kStopReasonCount = static_cast<std::size_t>(StopReason::kDriveNotFollowing) + 1;

const char* to_string(StopReason r);
/// The stop a drive's fault calls for (kNone for none).
StopReason stop_reason_of(DriveFault f);

// The default limits (see the fields below).
inline constexpr double kDefaultFollowingError_rad = 0.05;
inline constexpr double kDefaultJointMargin_rad = 0.02;
inline constexpr std::uint32_t kDefaultFeedbackTimeoutTicks = 3;
inline constexpr std::uint32_t kDefaultEnableTimeoutTicks = 500;
inline constexpr std::uint32_t kDefaultFrozenTicks = 5;
inline constexpr std::uint32_t kDefaultNotFollowingTicks = 5;

struct SupervisorLimits {
  double following_error_rad = kDefaultFollowingError_rad;              // ~ 20 mm at the tool
  double joint_margin_rad = kDefaultJointMargin_rad;                    // beyond the joint limits before stopping
  std::uint32_t feedback_timeout_ticks = kDefaultFeedbackTimeoutTicks;  // consecutive ticks without fresh feedback
  std::uint32_t enable_timeout_ticks = kDefaultEnableTimeoutTicks;
  std::uint32_t frozen_ticks = kDefaultFrozenTicks;  // a still encoder of an arm that must move (FeedbackPlausibility)
  std::uint32_t not_following_ticks = kDefaultNotFollowingTicks;  // a drive beyond its rating (FeedbackPlausibility)
  bool check_plausibility = true;  // FeedbackPlausibility on (off: every fresh sample is taken as it is)
};

struct SupervisorVerdict {
  StopReason reason = StopReason::kNone;
  std::int16_t arm = 0;  // 1..3, or 0 for the whole robot
  double value = 0.0;    // the offending number, if any
};

class Supervisor {
 public:
  Supervisor() = default;
  Supervisor(const SupervisorLimits& limits, const Limits& joint_limits) : limits_(limits), joint_(joint_limits) {}

  /// Feedback health; call every tick with the feedback just read.
  SupervisorVerdict check_feedback(const DriveFeedback& fb, bool expect_enabled);
  /// |alpha_d - alpha| within the following-error limit on every arm.
  SupervisorVerdict check_following(const Vec3& alpha_d_rad, const Vec3& alpha_rad) const;
  /// Every measured angle within the joint limits widened by the margin.
  SupervisorVerdict check_joint_limits(const Vec3& alpha_rad) const;
  /// Both (the following error first), while the robot follows a reference.
  SupervisorVerdict check_tracking(const Vec3& alpha_d_rad, const Vec3& alpha_rad) const;
  /// Counts ticks spent enabling; kEnableTimeout once over the limit.
  SupervisorVerdict check_enabling(std::uint32_t ticks_enabling) const;

  void reset() { missing_ = {}; }

 private:
  SupervisorLimits limits_{};
  Limits joint_{};
  std::array<std::uint32_t, kNumArms> missing_{};
};

}  // namespace robotenis
