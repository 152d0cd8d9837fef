// Is each drive's feedback a measurement of its arm, and does each drive obey?
// Checked by the read task on every fresh sample, before the estimator takes it:
//
//   jump        a sample farther from the last one than the drive can move in
//               the time since (kJumpRateFactor x its velocity limit x the
//               clock's gap; after a late tick, from the last sample before
//               it, as the first samples after it may be buffered ones): the
//               sample is not the arm's position. On the reference robot a step
//               above 1.5 x 15 rad/s x 1 ms = 0.0225 rad is caught on the tick
//               it arrives.
//   frozen      the drive was told to move (|velocity reference| above
//               kFrozenMinRate) and the robot's own model says the arm must
//               move (|desired rate| above it too), yet the position has not
//               changed by a single count for `frozen_ticks` ticks. A healthy
//               arm tracking 0.02 rad/s moves ~4 counts a tick on the reference
//               robot. An encoder that has not changed since the last tick is
//               not taken as a drive that does not follow (the frozen check
//               judges it).
//   not following  the drive's velocity (the rate of its encoder) differs from
//               the reference it was sent by more than its torque rating allows
//               a velocity loop (torque_limit / K_V: the drive is at its limit,
//               or delivers nothing), for `not_following_ticks` ticks in a row.
//               Model-free, and counted only while the arm is also off its
//               desired angle by kNotFollowingErrorShare of the following-error
//               limit (0.01 rad): a drive at its limit that still tracks is no
//               drive fault.
//
// An encoder found implausible stays distrusted until the next fault reset:
// the estimator carries that arm on at the desired rate instead (the drive's
// own velocity loop still follows its reference), so that the stop is made
// from the other arms' feedback and the desired state, not from the bad encoder.
// Pure logic, allocation-free.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "params/robot_params.hpp"
#include "supervision/supervisor.hpp"

namespace robotenis {

/// A step above this times the velocity limit times the time since the last sample is a jump.
inline constexpr double kJumpRateFactor = 1.5;
/// Commanded and desired rates above this [rad/s] must move the encoder.
inline constexpr double kFrozenMinRate_rad_s = 0.02;
/// The share of the following-error limit a drive's position error must exceed for the following check.
inline constexpr double kNotFollowingErrorShare = 0.2;
/// The window of the drive-following check. [ticks]
inline constexpr std::size_t kFollowWindowTicks = 4;

class FeedbackPlausibility {
 public:
  FeedbackPlausibility() = default;
  FeedbackPlausibility(double period_s, const DriveParams& drive, const SupervisorLimits& limits);

  /// What the read task knows of the last tick when a fresh sample of `axis` arrives.
  struct Sample {
    double position_rad = 0.0;      // the sample
    double previous_rad = 0.0;      // the axis's last trusted sample
    double reach_from_rad = 0.0;    // the sample a step is judged from (the last, or the last before a late tick)
    std::uint32_t gap_ticks = 1;    // periods since that one (by the clock)
    bool have_previous = false;     // there are both
    bool closed_loop = false;       // last tick the drives followed a reference in closed loop
    double velocity_ref_rad_s = 0;  // the reference sent last tick
    double desired_rate_rad_s = 0;  // the model's rate over this tick
  };

  /// kNone, or kEncoderImplausible for `axis` (0..2); then the axis is distrusted.
  SupervisorVerdict check_sample(int axis, const Sample& s);
  /// Every tick with every sample taken: kDriveNotFollowing for the first drive whose
  /// rate has missed its reference beyond its rating for too long. The rate and the
  /// reference are both means over the last kFollowWindowTicks ticks (a delayed or
  /// reordered sample moves the positions between, not the window's ends).
  /// `velocity_ref_rad_s` is the one sent last tick, `alpha_rad` this tick's samples.
  /// `error_rad` is this tick's desired - measured angle: the check counts only
  /// while it exceeds kNotFollowingErrorShare of the following-error limit (a
  /// drive at its torque limit for a few ticks that still tracks, e.g. a plant
  /// 1.2 x heavier than modelled, 1.1 mm off its path, is not stopped for).
  SupervisorVerdict check_following(const Vec3& alpha_rad, const Vec3& velocity_ref_rad_s, const Vec3& error_rad,
                                    bool closed_loop);

  bool distrusted(int axis) const { return distrusted_[static_cast<std::size_t>(axis)]; }
  /// A fault reset: every encoder is trusted again, every count restarts.
  void reset();

  /// The largest velocity error a drive's loop has within its torque rating. [rad/s]
  double not_following_rad_s() const { return not_following_rad_s_; }

 private:
  double period_s_ = 0.0;
  double rate_limit_rad_s_ = 0.0;
  double not_following_rad_s_ = 0.0;
  double not_following_error_rad_ = 0.0;
  std::uint32_t frozen_ticks_ = kDefaultFrozenTicks;
  std::uint32_t not_following_ticks_ = kDefaultNotFollowingTicks;
  std::array<bool, kNumArms> distrusted_{};
  std::array<std::uint32_t, kNumArms> still_{};              // consecutive samples unchanged while told to move
  std::array<std::uint32_t, kNumArms> off_ref_{};            // consecutive ticks beyond the rating
  std::array<Vec3, kFollowWindowTicks + 1> window_alpha_{};  // the last samples (ring)
  std::array<Vec3, kFollowWindowTicks> window_ref_{};        // the references sent before each (ring)
  std::size_t window_next_ = 0;
  std::size_t window_filled_ = 0;  // consecutive closed-loop ticks in the ring
};

}  // namespace robotenis
