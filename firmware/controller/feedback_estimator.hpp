// The read task's estimator: the measured joint angles and their rates from the
// drives' feedback. The rate is taken over the whole gap since an axis's last
// fresh sample, however many ticks it spans. A missing sample is carried on:
// while the drives follow a reference in closed loop (the motion, the approach,
// the stop along the path, a hold), at the rate it asks for over the coming tick
// (which a tracking robot has: 0 for a hold); else at the last rate. Carrying the
// last rate through a hold would walk the estimate away from the held pose and
// the control law would drive the arm after it. The supervisor stops the robot
// if samples stay missing.
//
// Reads:  feedback, following_path, rate_over_next_tick_rad_s (the last tick's).
// Writes: alpha_rad, alpha_dot_rad_s, all_measured, have_feedback, counters.stale_feedback.
#pragma once

#include <array>
#include <cstdint>

#include "controller/tick_signals.hpp"

namespace robotenis {

class FeedbackEstimator {
 public:
  FeedbackEstimator() = default;
  explicit FeedbackEstimator(double period_s) : period_(period_s) {}

  void update(TickSignals& pins);

 private:
  double period_ = 0.0;
  Vec3 alpha_ = Vec3::Zero();
  Vec3 rate_ = Vec3::Zero();
  Vec3 last_fresh_alpha_ = Vec3::Zero();  // the last sample of each axis
  std::array<std::uint32_t, kNumArms> ticks_since_fresh_{};
  bool have_previous_ = false;  // every axis has been sampled at least once
};

}  // namespace robotenis
