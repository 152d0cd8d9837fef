// Cartesian straight-line segments with the 4-5-6-7 interpolating polynomial
// s(u) = 35u^4 - 84u^5 + 70u^6 - 20u^7 (SPEC section 6), and rest-to-rest
// motions of chained segments. Fixed capacity; evaluation never allocates.
#pragma once

#include <array>
#include <cstdint>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"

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

/// One Cartesian sample: position, velocity, acceleration, jerk.
struct CartesianSample {
  Vec3 p_m = Vec3::Zero();
  Vec3 v_m_s = Vec3::Zero();
  Vec3 a_m_s2 = Vec3::Zero();
  Vec3 j_m_s3 = Vec3::Zero();
};

class Segment {
 public:
  /// The shortest segment from `start` to `end` under v_max and a_max:
  /// T = max(2.1875 D / v_max, sqrt(7.5131884 D / a_max)).
  /// @retval kInvalidArgument  non-finite point, zero length, a limit that is not > 0,
  ///                           or limits so low that the segment would last over kMaxSegmentDuration_s
  static Result<Segment> make(const Vec3& start_m, const Vec3& end_m, double v_max_m_s, double a_max_m_s2);

  /// Sample at local time t in [0, duration]; clamped outside (at rest at the ends).
  CartesianSample eval(double t_s) const;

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
class Motion {
 public:
  static constexpr int kMaxWaypoints = 256;
  static constexpr int kMaxSegments = kMaxWaypoints - 1;

  /// Builds the chained segments. Errors name the segment (`index`, 1-based).
  /// @retval kInvalidArgument  fewer than 2 waypoints, a bad limit, a zero-length segment
  /// @retval kCapacityExceeded more than kMaxWaypoints waypoints, or the segments together
  ///                           last more than kMaxMotionDuration_s
  Result<void> build(const Vec3* waypoints_m, int count, double v_max_m_s, double a_max_m_s2);

  int segment_count() const { return count_; }
  const Segment& segment(int i) const { return segments_[static_cast<std::size_t>(i)]; }
  /// Start time of segment i (i = count gives the total duration).
  double segment_start_s(int i) const { return start_s_[static_cast<std::size_t>(i)]; }
  double duration_s() const { return start_s_[static_cast<std::size_t>(count_)]; }

  /// Index of the segment active at time t (0-based; clamped to the first and last).
  /// A binary search over the segment start times (at most 8 steps).
  int segment_at(double t_s) const;
  /// The same, starting from `hint` (the segment of a nearby earlier time): constant
  /// time when t is in that segment or the next, as it is tick after tick.
  int segment_at(double t_s, int hint) const;
  /// Sample at time t from the motion's start; at rest before 0 and after the end.
  CartesianSample eval(double t_s) const;
  /// The same, with segment_at(t, hint): constant time along a motion.
  CartesianSample eval(double t_s, int hint) const;

 private:
  std::array<Segment, kMaxSegments> segments_{};
  std::array<double, kMaxWaypoints> start_s_{};
  int count_ = 0;
};

/// Limits checked when a motion is validated, beyond the kinematic ones.
struct MotionCheckOptions {
  double sample_period_s = 0.001;  // the motion is checked at this spacing along each segment at most
  /// ... and at this many intervals per segment at least, however short the
  /// segment: a segment shorter than a tick is checked inside, not only at its
  /// resting ends. 1 checks the ends only.
  int min_samples_per_segment = 64;
  bool check_joint_velocity = true;  // |alpha_dot| (+ |alpha_ddot| h / 2) within the drive velocity limit
  bool check_torque = true;          // the feed-forward torque (full model) within the drive torque limit
};

/// Validates a motion before it may run: every waypoint inside the workspace
/// and reachable, and along every segment (sampled at h = min(sample_period_s,
/// T / min_samples_per_segment) and at both ends) reachability, joint limits,
/// conditioning, the joint velocity and the torque the motion needs.
/// Between two samples the joint rate is bounded to first order: each sample
/// checks |alpha_dot| + |alpha_ddot| h / 2 against the drive's velocity limit,
/// so that a peak between samples cannot pass unseen. The torque check
/// rejects accelerations the drives cannot give (a_max far above the robot's).
/// The error's `index` is the 1-based segment, `arm` the arm concerned (if any)
/// and `what` the reason.
/// @retval kOutsideWorkspace, kUnreachable, kJointLimit, kNearSingular, kInvalidArgument,
///         (kJointLimit also for a joint rate or a torque above the drive's limit)
Result<void> validate_motion(const Motion& motion, const DeltaKinematics& kin, const MotionCheckOptions& options = {});

}  // namespace robotenis
