// Planning a motion that passes through its interior waypoints without
// stopping (at rest at the first and the last waypoint).
//
// Each segment, waypoint k to k+1, is flown as up to three PolySegment pieces:
// a transition out of via-point k, a cruise along the straight line at the
// segment's cruise speed, and a transition into via-point k+1. At a via-point
// the velocity lies along the bisector of the incoming and outgoing directions
// (zero at a reversal), with zero acceleration and jerk, so the pieces join
// continuously to the jerk (C³). The planner chooses the cruise speeds, the
// transition lengths and the via speeds so that the total time is short and
// the speed and acceleration limits hold along the whole curve (checked with
// PolySegment::peaks, with bounds between the samples).
//
// Allocation-free (the caller owns the output array), bounded (every search
// has a fixed number of steps) and deterministic.
#pragma once

#include "core/status.hpp"
#include "planning/poly_segment.hpp"

namespace robotenis {

/// The reference robot's limits: 4 m/s and 10 g (SPEC section 1).
inline constexpr double kDefaultSpeedLimit_m_s = 4.0;
inline constexpr double kDefaultAccelLimit_m_s2 = 98.1;

struct PassThroughLimits {
  double v_max_m_s = kDefaultSpeedLimit_m_s;
  double a_max_m_s2 = kDefaultAccelLimit_m_s2;
  /// Spacing of the samples at which the limits are checked along each piece.
  double check_spacing_s = 1e-3;
  /// Rounds of the local search over the via speeds (0: the first feasible plan).
  int improve_rounds = 2;
};

/// One piece of a planned motion and the segment (0-based) it belongs to.
struct PlannedPiece {
  PolySegment poly{};
  int segment = 0;
  double start_s = 0.0;  // its start along the motion (PassThroughMotion sets it)
};

/// The most pieces a segment is flown as.
inline constexpr int kPiecesPerSegment = 3;

/// Plans `count` waypoints into pieces written to `out` (capacity `out_capacity`,
/// at most kPiecesPerSegment per segment).
/// @retval the number of pieces
/// @retval kInvalidArgument   a bad limit, fewer than 2 waypoints, a non-finite or repeated
///                            waypoint (`index` names the segment)
/// @retval kCapacityExceeded  more waypoints than the planner's bound, or too small an output
Result<int> plan_pass_through(const Vec3* waypoints_m, int count, const PassThroughLimits& limits, PlannedPiece* out,
                              int out_capacity);

/// The largest number of waypoints plan_pass_through() takes.
inline constexpr int kMaxPassThroughWaypoints = 256;

}  // namespace robotenis
