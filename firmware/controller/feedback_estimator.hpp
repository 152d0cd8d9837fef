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
// Every fresh sample is first checked (FeedbackPlausibility): an encoder that
// jumped or froze is distrusted from then on (until a fault reset) and its arm
// carried on at the desired rate like a missing sample, from the desired angle
// (a frozen encoder's last samples were not the arm's); the drives' rates are
// checked against the references they were sent.
//
// Reads:  feedback, following_path, drive_output, rate_over_next_tick_rad_s,
//         velocity_ref_rad_s, alpha_d_rad (the last tick's), fault_reset.
// Writes: alpha_rad, alpha_dot_rad_s, all_measured, have_feedback, feedback_verdict,
//         counters.stale_feedback.
#pragma once

#include <array>
#include <cstdint>

#include "controller/tick_signals.hpp"
#include "supervision/feedback_plausibility.hpp"

namespace robotenis {

class FeedbackEstimator {
 public:
  FeedbackEstimator() = default;
  explicit FeedbackEstimator(double period_s) : period_(period_s) {}
  FeedbackEstimator(double period_s, const DriveParams& drive, const SupervisorLimits& limits)
      : period_(period_s), plausibility_(period_s, drive, limits), checked_(limits.check_plausibility) {}

  void update(TickSignals& pins);
  const FeedbackPlausibility& plausibility() const { return plausibility_; }

 private:
  /// Takes a fresh sample of axis i, or refuses it (jump, frozen): false.
  bool take(int i, const AxisFeedback& a, TickSignals& pins);
  void carry(int i, const TickSignals& pins);

  double period_ = 0.0;
  FeedbackPlausibility plausibility_{};
  bool checked_ = false;  // plausibility checks on (configured with the drive's limits)
  Vec3 alpha_ = Vec3::Zero();
  Vec3 rate_ = Vec3::Zero();
  Vec3 last_fresh_alpha_ = Vec3::Zero();  // the last sample of each axis
  std::array<std::uint32_t, kNumArms> ticks_since_fresh_{};
  std::array<double, kNumArms> ref_alpha_{};  // the sample a step is judged from, and its clock
  std::array<std::uint64_t, kNumArms> ref_us_{};
  std::array<bool, kNumArms> sampled_{};  // the axis has had a trusted sample
  std::uint64_t last_tick_us_ = 0;
  std::uint32_t catch_up_ticks_ = 0;       // ticks left after a late one, for the jump check
  std::uint32_t catch_up_loop_ticks_ = 0;  // and for the drive-following check
  bool have_tick_ = false;
  bool have_previous_ = false;  // every axis has been sampled at least once
};

}  // namespace robotenis
