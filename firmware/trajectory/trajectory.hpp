// Cartesian straight-line segments with the 4-5-6-7 interpolating polynomial
// s(u) = 35u^4 - 84u^5 + 70u^6 - 20u^7 (SPEC section 6), and rest-to-rest
// motions of chained segments. Fixed capacity; evaluation never allocates.
#pragma once

#include <array>
#include <cstdint>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"
#include "trajectory/motion_path.hpp"

namespace robotenis {

/// The longest segment the project accepts: limits that would stretch one
/// segment beyond this are taken for a mistake (a v_max in mm/s, say).
inline constexpr double kMaxSegmentDuration_s = 600.0;
/// The longest motion the project accepts, all its segments together: ten
/// minutes of flight (600 000 ticks of 1 ms), bounded so that no input can
/// make a run, its validation or its log grow without limit.
inline constexpr double kMaxMotionDuration_s = 600.0;

/// Peak of ds/du, at u = 1/2.
inline constexpr double kPeakVelocityFactor = 35.0 / 16.0;
/// Peak of |d2s/du2| = 420 u^2 (1-u)^2 (1-2u), at u* = (5 - sqrt 5) / 10.
double peak_acceleration_factor();

class Segment {
 public:
  /// The shortest segment from `start` to `end` under v_max and a_max:
  /// T = max(2.1875 D / v_max, sqrt(7.5131884 D / a_max)).
  /// @retval kInvalidArgument  non-finite point, zero length, a limit that is not > 0,
  ///                           or limits so low that the segment would last over kMaxSegmentDuration_s
  static Result<Segment> make(const Vec3& start_m, const Vec3& end_m, double v_max_m_s, double a_max_m_s2);

  /// Sample at local time t in [0, duration]; clamped outside (at rest at the ends).
  CartesianSample eval(double t_s) const;

  /// The same segment flown `factor` (>= 1) times slower: its duration times `factor`.
  /// @retval kInvalidArgument  a factor below 1 or not finite, or a duration over kMaxSegmentDuration_s
  Result<Segment> stretched(double factor) const;

  const Vec3& start() const { return start_; }
  const Vec3& end() const { return end_; }
  double duration_s() const { return duration_s_; }
  double length_m() const { return (end_ - start_).norm(); }

 private:
  Vec3 start_ = Vec3::Zero();
  Vec3 end_ = Vec3::Zero();
  double duration_s_ = 0.0;
};

/// A rest-to-rest motion through up to kMaxWaypoints waypoints.
class Motion final : public MotionPath {
 public:
  static constexpr int kMaxWaypoints = 256;
  static constexpr int kMaxSegments = kMaxWaypoints - 1;

  /// Builds the chained segments. Errors name the segment (`index`, 1-based).
  /// @retval kInvalidArgument  fewer than 2 waypoints, a bad limit, a zero-length segment
  /// @retval kCapacityExceeded more than kMaxWaypoints waypoints, or the segments together
  ///                           last more than kMaxMotionDuration_s
  Result<void> build(const Vec3* waypoints_m, int count, double v_max_m_s, double a_max_m_s2);

  /// Flies segment i (0-based) `factor` times slower (Segment::stretched); the
  /// later segments start later by what it gained.
  Result<void> stretch_segment(int i, double factor);

  int segment_count() const override { return count_; }
  const Segment& segment(int i) const { return segments_[static_cast<std::size_t>(i)]; }
  /// Start time of segment i (i = count gives the total duration).
  double segment_start_s(int i) const { return start_s_[static_cast<std::size_t>(i)]; }
  double duration_s() const override { return start_s_[static_cast<std::size_t>(count_)]; }

  // As a MotionPath: one piece per segment.
  int piece_count() const override { return count_; }
  double piece_start_s(int i) const override { return segment_start_s(i); }
  int segment_of_piece(int i) const override { return i; }
  int piece_at(double t_s, int hint) const override { return segment_at(t_s, hint); }
  Vec3 start_point() const override { return count_ > 0 ? segments_[0].start() : Vec3::Zero(); }
  Vec3 end_point() const override {
    return count_ > 0 ? segments_[static_cast<std::size_t>(count_ - 1)].end() : Vec3::Zero();
  }

  /// Index of the segment active at time t (0-based; clamped to the first and last).
  /// A binary search over the segment start times (at most 8 steps).
  int segment_at(double t_s) const;
  /// The same, starting from `hint` (the segment of a nearby earlier time): constant
  /// time when t is in that segment or the next, as it is tick after tick.
  int segment_at(double t_s, int hint) const;
  /// Sample at time t from the motion's start; at rest before 0 and after the end.
  CartesianSample eval(double t_s) const;
  /// The same, with segment_at(t, hint): constant time along a motion.
  CartesianSample eval(double t_s, int hint) const override;

 private:
  std::array<Segment, kMaxSegments> segments_{};
  std::array<double, kMaxWaypoints> start_s_{};
  int count_ = 0;
};

/// Share of the drives' torque limit a motion may use by default (the rest is
/// the controller's margin for what the model does not know).
inline constexpr double kDefaultTorqueMargin = 0.9;

/// Limits checked when a motion is validated, beyond the kinematic ones.
struct MotionCheckOptions {
  double sample_period_s = 0.001;  // the motion is checked at this spacing along each piece at most
  /// ... and at this many intervals per piece at least, however short the
  /// piece: a segment shorter than a tick is checked inside, not only at its
  /// resting ends. 1 checks the ends only.
  int min_samples_per_segment = 64;
  bool check_joint_velocity = true;  // |alpha_dot| (+ |alpha_ddot| h / 2) within the drive velocity limit
  /// The torque the motion needs (the full model, every sample period, with a
  /// bound between samples; planning/feasibility.hpp) within `torque_margin`
  /// of the drives' torque limit.
  bool check_torque = true;
  double torque_margin = kDefaultTorqueMargin;
};

/// Validates a motion before it may run, piece by piece (a rest-to-rest Motion
/// has one piece a segment; a pass-through plan up to three): sampled at
/// h = min(sample_period_s, T / min_samples_per_segment) and at both ends of
/// each piece, every sample inside the workspace, reachable, within the joint
/// limits and well conditioned; between two samples the box holds the platform
/// (each axis within h^2/8 max|p''| of the samples) and the joint rate is
/// bounded to first order (|alpha_dot| + |alpha_ddot| h / 2 within the drive's
/// velocity limit), so that what lies between samples cannot pass unseen.
/// Then, with check_torque, the torque the motion needs (planning/feasibility.hpp)
/// within `torque_margin` of the drives' limit: kDriveLimit naming the drive
/// (`arm`), the torque needed (`value`), the allowed one (`limit`) and the time
/// (in the context line). `index` is the 1-based segment, `what` the reason.
/// @retval kOutsideWorkspace, kUnreachable, kJointLimit, kNearSingular, kDriveLimit, kInvalidArgument
Result<void> validate_path(const MotionPath& path, const DeltaKinematics& kin, const MotionCheckOptions& options = {});
/// validate_path() of a rest-to-rest motion.
inline Result<void> validate_motion(const Motion& motion, const DeltaKinematics& kin,
                                    const MotionCheckOptions& options = {}) {
  return validate_path(motion, kin, options);
}

}  // namespace robotenis
