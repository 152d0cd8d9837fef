#include "controller/feedback_estimator.hpp"

#include <cmath>

namespace robotenis {

void FeedbackEstimator::update(TickSignals& pins) {
  bool all_fresh = true;
  for (int i = 0; i < kNumArms; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const AxisFeedback& a = pins.feedback.axis[k];
    ++ticks_since_fresh_[k];
    if (a.fresh && std::isfinite(a.position_rad)) {
      if (have_previous_) {
        rate_[i] = (a.position_rad - last_fresh_alpha_[i]) / (static_cast<double>(ticks_since_fresh_[k]) * period_);
      }
      alpha_[i] = a.position_rad;
      last_fresh_alpha_[i] = a.position_rad;
      ticks_since_fresh_[k] = 0;
    } else {
      all_fresh = false;
      ++pins.counters.stale_feedback;
      const double rate = pins.following_path ? pins.rate_over_next_tick_rad_s[i] : rate_[i];
      alpha_[i] += rate * period_;
      rate_[i] = rate;
    }
  }
  have_previous_ = have_previous_ || all_fresh;
  pins.alpha_rad = alpha_;
  pins.alpha_dot_rad_s = rate_;
  pins.all_measured = all_fresh;
  pins.have_feedback = have_previous_;
}

}  // namespace robotenis
