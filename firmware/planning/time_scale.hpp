// --time-scale auto: a motion the drives cannot fly is slowed until they can.
//
// Flying a segment k times slower divides its speeds by k and its
// accelerations by k^2, and so the inertial and velocity-product torques by
// k^2; gravity's share does not change. A segment that needs the ratio r of
// the allowed torque (or of the velocity limit) is therefore slowed by
// sqrt(r) (by r for a joint rate), a little more, and checked again, until
// every segment passes. A rest-to-rest Motion is slowed segment by segment; a
// pass-through plan, whose segments share their via-point speeds, is planned
// again under lower speed and acceleration limits (v/k, a/k^2) as a whole.
#pragma once

#include <array>

#include "planning/feasibility.hpp"
#include "planning/pass_through_motion.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

/// What the slowing did: per segment (0-based) the factor its duration grew by (1: untouched).
struct TimeScaleReport {
  std::array<double, Motion::kMaxSegments> factor{};
  int segments = 0;
  int slowed = 0;  // segments with factor > 1
  int rounds = 0;  // check-and-slow rounds taken
};

/// The most check-and-slow rounds before giving up.
inline constexpr int kMaxTimeScaleRounds = 40;

/// Slows the infeasible segments of `motion` until check_feasibility passes.
/// @retval kInvalidArgument  a segment that no slowing makes feasible (gravity alone
///                           needs more than the allowed torque), named with its drive and torque
Result<TimeScaleReport> time_scale_auto(Motion& motion, const DeltaKinematics& kin, const InverseDynamics& dyn,
                                        const FeasibilityOptions& opt);

/// The same for a pass-through plan of `waypoints`: planned again under `limits`
/// scaled down until feasible; `limits` holds the limits finally used.
Result<TimeScaleReport> time_scale_auto(PassThroughMotion& motion, const Vec3* waypoints_m, int count,
                                        PassThroughLimits& limits, const DeltaKinematics& kin,
                                        const InverseDynamics& dyn, const FeasibilityOptions& opt);

/// One line naming a violation: "segment 3, drive 2: 160.2 N m needed at t = 1.234 s, above 135.0 N m (0.90 x 150 N
/// m)". `out` gets at most `size` characters.
void describe(const FeasibilityViolation& v, double torque_margin, char* out, int size);

}  // namespace robotenis
