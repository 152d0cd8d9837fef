#include "controller/feedback_estimator.hpp"

#include <cmath>

namespace robotenis {
namespace {
// Ticks after a late tick during which the plausibility of a step is judged from before it.
constexpr std::uint32_t kCatchUpTicks = 2;
// Ticks after a late tick without the drive-following check: the loop closes the lag the late
// tick left at the drives' torque limit (measured: 5 periods late at 4 m/s, about 15 ticks).
constexpr std::uint32_t kCatchUpLoopTicks = 30;
}  // namespace

void FeedbackEstimator::carry(int i, const TickSignals& pins) {
  const double rate = pins.following_path ? pins.rate_over_next_tick_rad_s[i] : rate_[i];
  alpha_[i] += rate * period_;
  rate_[i] = rate;
}

bool FeedbackEstimator::take(int i, const AxisFeedback& a, TickSignals& pins) {
  const auto k = static_cast<std::size_t>(i);
  if (checked_) {
    FeedbackPlausibility::Sample s;
    s.position_rad = a.position_rad;
    s.previous_rad = last_fresh_alpha_[i];
    s.reach_from_rad = ref_alpha_[k];
    // By the clock, from the reference sample: a tick that came late has let the arm move for
    // longer than a period.
    const double gap_us = static_cast<double>(pins.tick_time_us - ref_us_[k]);
    s.gap_ticks = static_cast<std::uint32_t>(std::fmax(1.0, std::ceil(gap_us / (1e6 * period_) - 0.5)));
    s.have_previous = sampled_[k];
    s.closed_loop = pins.following_path && pins.drive_output == DriveOutput::kClosedLoop;
    s.velocity_ref_rad_s = pins.velocity_ref_rad_s[i];
    s.desired_rate_rad_s = pins.rate_over_next_tick_rad_s[i];
    const SupervisorVerdict v = plausibility_.check_sample(i, s);
    if (v.reason != StopReason::kNone) {
      if (pins.feedback_verdict.reason == StopReason::kNone) pins.feedback_verdict = v;
      // A frozen encoder's last samples were not the arm's: the desired angle is the better guess.
      if (v.value == 0.0) alpha_[i] = pins.alpha_d_rad[i];
      return false;
    }
  }
  if (sampled_[k])
    rate_[i] = (a.position_rad - last_fresh_alpha_[i]) / (static_cast<double>(ticks_since_fresh_[k]) * period_);
  alpha_[i] = a.position_rad;
  last_fresh_alpha_[i] = a.position_rad;
  ticks_since_fresh_[k] = 0;
  sampled_[k] = true;
  // After a late tick the first samples may be the SYNCs' of before it (buffered, fresh to the
  // port): the step is judged from the last sample before it until the catch-up is over.
  if (catch_up_ticks_ == 0U) {
    ref_alpha_[k] = a.position_rad;
    ref_us_[k] = pins.tick_time_us;
  }
  return true;
}

void FeedbackEstimator::update(TickSignals& pins) {
  pins.feedback_verdict = SupervisorVerdict{};
  if (pins.fault_reset) plausibility_.reset();  // the operator's reset: every encoder is trusted again
  const bool late = have_tick_ && pins.tick_time_us - last_tick_us_ > static_cast<std::uint64_t>(1.5e6 * period_);
  catch_up_ticks_ = late ? kCatchUpTicks : (catch_up_ticks_ > 0U ? catch_up_ticks_ - 1U : 0U);
  catch_up_loop_ticks_ = late ? kCatchUpLoopTicks : (catch_up_loop_ticks_ > 0U ? catch_up_loop_ticks_ - 1U : 0U);
  last_tick_us_ = pins.tick_time_us;
  have_tick_ = true;
  bool all_fresh = true;
  for (int i = 0; i < kNumArms; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const AxisFeedback& a = pins.feedback.axis[k];
    ++ticks_since_fresh_[k];
    const bool usable = a.fresh && std::isfinite(a.position_rad);
    if (usable && !plausibility_.distrusted(i) && take(i, a, pins)) continue;
    all_fresh = false;
    if (!usable) ++pins.counters.stale_feedback;
    carry(i, pins);
  }
  have_previous_ = have_previous_ || all_fresh;
  if (checked_) {
    bool closed_loop = all_fresh && pins.following_path && pins.drive_output == DriveOutput::kClosedLoop;
    for (const AxisFeedback& a : pins.feedback.axis) closed_loop = closed_loop && a.enabled;
    closed_loop = closed_loop && catch_up_loop_ticks_ == 0U;  // a late tick: the drives catch up at their limit
    // This tick's desired angle: the last one carried over the tick at the rate asked for.
    const Vec3 error = pins.alpha_d_rad + pins.rate_over_next_tick_rad_s * period_ - alpha_;
    const SupervisorVerdict v = plausibility_.check_following(alpha_, pins.velocity_ref_rad_s, error, closed_loop);
    if (pins.feedback_verdict.reason == StopReason::kNone) pins.feedback_verdict = v;
  }
  pins.alpha_rad = alpha_;
  pins.alpha_dot_rad_s = rate_;
  pins.all_measured = all_fresh;
  pins.have_feedback = have_previous_;
}

}  // namespace robotenis
