#include "supervision/feedback_plausibility.hpp"

#include <cmath>

namespace robotenis {

FeedbackPlausibility::FeedbackPlausibility(double period_s, const DriveParams& drive, const SupervisorLimits& limits)
    : period_s_(period_s),
      rate_limit_rad_s_(drive.velocity_limit_rad_s),
      not_following_rad_s_(drive.velocity_gain_Nms_per_rad > 0.0
                               ? drive.torque_limit_Nm / drive.velocity_gain_Nms_per_rad
                               : drive.velocity_limit_rad_s),
      not_following_error_rad_(kNotFollowingErrorShare * limits.following_error_rad),
      frozen_ticks_(limits.frozen_ticks),
      not_following_ticks_(limits.not_following_ticks) {}

void FeedbackPlausibility::reset() {
  distrusted_ = {};
  still_ = {};
  off_ref_ = {};
  window_filled_ = 0;
}

SupervisorVerdict FeedbackPlausibility::check_sample(int axis, const Sample& s) {
  const auto k = static_cast<std::size_t>(axis);
  const auto arm = static_cast<std::int16_t>(axis + 1);
  if (!s.have_previous) return {};
  const double step = std::fabs(s.position_rad - s.reach_from_rad);
  const double reach = kJumpRateFactor * rate_limit_rad_s_ * static_cast<double>(s.gap_ticks) * period_s_;
  if (step > reach) {
    distrusted_[k] = true;
    return {StopReason::kEncoderImplausible, arm, step};
  }
  const bool told_to_move = s.closed_loop && std::fabs(s.velocity_ref_rad_s) > kFrozenMinRate_rad_s &&
                            std::fabs(s.desired_rate_rad_s) > kFrozenMinRate_rad_s;
  // Exactly equal: an encoder that moves changes by whole counts.
  still_[k] = told_to_move && s.position_rad == s.previous_rad ? still_[k] + 1U : 0U;
  if (still_[k] >= frozen_ticks_) {
    distrusted_[k] = true;
    return {StopReason::kEncoderImplausible, arm, 0.0};
  }
  return {};
}

SupervisorVerdict FeedbackPlausibility::check_following(const Vec3& alpha_rad, const Vec3& velocity_ref_rad_s,
                                                        const Vec3& error_rad, bool closed_loop) {
  if (!closed_loop) {
    window_filled_ = 0;
    off_ref_ = {};
    return {};
  }
  constexpr std::size_t kRing = kFollowWindowTicks + 1;
  window_alpha_[window_next_ % kRing] = alpha_rad;
  window_ref_[window_next_ % kFollowWindowTicks] = velocity_ref_rad_s;
  ++window_next_;
  if (window_filled_ < kRing) ++window_filled_;
  if (window_filled_ < kRing) return {};
  const Vec3& oldest = window_alpha_[window_next_ % kRing];  // kFollowWindowTicks ticks ago
  Vec3 mean_ref = Vec3::Zero();
  for (const Vec3& u : window_ref_) mean_ref += u;
  mean_ref /= static_cast<double>(kFollowWindowTicks);
  const double span_s = static_cast<double>(kFollowWindowTicks) * period_s_;
  SupervisorVerdict v{};
  for (int i = 0; i < kNumArms; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double miss = std::fabs(mean_ref[i] - (alpha_rad[i] - oldest[i]) / span_s);
    const bool off = miss > not_following_rad_s_ && std::fabs(error_rad[i]) > not_following_error_rad_;
    off_ref_[k] = !distrusted_[k] && still_[k] == 0U && off ? off_ref_[k] + 1U : 0U;
    if (off_ref_[k] >= not_following_ticks_ && v.reason == StopReason::kNone) {
      v = {StopReason::kDriveNotFollowing, static_cast<std::int16_t>(i + 1), miss};
    }
  }
  return v;
}

}  // namespace robotenis
