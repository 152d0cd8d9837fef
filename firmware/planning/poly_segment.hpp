// A Cartesian segment given by its boundary states: position, velocity,
// acceleration and jerk at both ends, joined by the one polynomial of degree 7
// per axis that meets them (the same family as the 4-5-6-7 profile, which is
// the case of a straight line with every derivative zero at both ends). Chained
// segments that share their boundary states are continuous to the jerk (C³).
//
// Limits are checked along the curve: sampled at a fixed spacing h, plus a
// bound on what lies between two samples (for a vector function f, the curve
// between two samples is within h²/8 · max|f''| of its chord), with max|f''|
// bounded by its largest sample plus h/2 times a bound of the next derivative
// from the polynomial's coefficients. So a segment that passes
// check_limits() stays within them everywhere, not only at its samples.
#pragma once

#include <array>

#include "core/status.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

/// Position, velocity, acceleration and jerk at a segment's end.
struct BoundaryState {
  Vec3 p_m = Vec3::Zero();
  Vec3 v_m_s = Vec3::Zero();
  Vec3 a_m_s2 = Vec3::Zero();
  Vec3 j_m_s3 = Vec3::Zero();
};

/// Speed and acceleration along a segment, as check_limits() found them.
struct SegmentPeaks {
  double speed_m_s = 0.0;         // largest sampled |v|
  double accel_m_s2 = 0.0;        // largest sampled |a|
  double speed_bound_m_s = 0.0;   // a bound of |v| everywhere on the segment
  double accel_bound_m_s2 = 0.0;  // a bound of |a| everywhere on the segment
};

class PolySegment {
 public:
  static constexpr int kDegree = 7;
  static constexpr int kCoefficients = kDegree + 1;

  /// The polynomial from `from` to `to` in `duration_s`.
  /// @retval kInvalidArgument  a non-finite state, or a duration not in (0, kMaxSegmentDuration_s]
  static Result<PolySegment> make(const BoundaryState& from, const BoundaryState& to, double duration_s);
  /// The rest-to-rest straight line: the 4-5-6-7 profile.
  static Result<PolySegment> rest_to_rest(const Vec3& start_m, const Vec3& end_m, double duration_s);

  PolySegment() = default;

  /// Sample at local time t in [0, duration]; clamped outside.
  CartesianSample eval(double t_s) const;
  BoundaryState start_state() const;
  BoundaryState end_state() const;
  Vec3 start() const { return coeff_[0]; }
  Vec3 end() const;
  double duration_s() const { return duration_s_; }

  /// Peaks of speed and acceleration along the segment, sampled every `spacing_s`
  /// (at least 16 samples), with bounds for what lies between the samples.
  SegmentPeaks peaks(double spacing_s) const;
  /// peaks(spacing_s).speed_bound_m_s <= v_max_m_s && .accel_bound_m_s2 <= a_max_m_s2,
  /// the same verdict, but it stops at the first sample above a limit (whose
  /// bound would be above it too): the cheap test of a search.
  bool within_limits(double spacing_s, double v_max_m_s, double a_max_m_s2) const;

 private:
  static constexpr std::size_t kDerivatives = 5;  // position to snap: what eval() and peaks() use
  using Derivatives = std::array<Vec3, kDerivatives>;
  /// Position and its first M - 1 derivatives in time at t (clamped to the segment).
  template <std::size_t M>
  std::array<Vec3, M> derivatives(double t_s) const;
  /// The scan behind peaks(): false (and `pk` incomplete) as soon as a sampled
  /// speed is above `v_stop` or an acceleration above `a_stop`.
  bool scan(double spacing_s, double v_stop, double a_stop, SegmentPeaks& pk) const;
  /// sum_k |c_k| k!/(k-m)!: a bound of |d^m x / du^m| on [0, 1].
  double coefficient_bound(int m) const;

  // x(u) = sum_k coeff_[k] u^k, u = t / duration, per axis.
  std::array<Vec3, kCoefficients> coeff_{};
  double duration_s_ = 0.0;
};

}  // namespace robotenis
