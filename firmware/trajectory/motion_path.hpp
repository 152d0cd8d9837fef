// What the controller flies: a Cartesian path in time, made of pieces that are
// grouped into segments (waypoint to waypoint). A rest-to-rest Motion is one
// piece per segment; a pass-through plan (planning/pass_through_motion.hpp)
// flies each segment as up to three pieces without stopping at the via-points.
// The controller, the simulation and the checks see only this interface.
//
// Lookups take a hint (the piece of a nearby earlier time), so that sampling a
// path tick after tick is constant time.
#pragma once

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"

namespace robotenis {

/// One Cartesian sample: position, velocity, acceleration, jerk.
struct CartesianSample {
  Vec3 p_m = Vec3::Zero();
  Vec3 v_m_s = Vec3::Zero();
  Vec3 a_m_s2 = Vec3::Zero();
  Vec3 j_m_s3 = Vec3::Zero();
};

class MotionPath {
 public:
  virtual double duration_s() const = 0;
  /// Waypoint-to-waypoint segments (what a user numbers, 1-based, in reports).
  virtual int segment_count() const = 0;
  virtual int piece_count() const = 0;
  /// Start time of piece i (i = piece_count() gives the duration).
  virtual double piece_start_s(int i) const = 0;
  /// The segment (0-based) piece i belongs to.
  virtual int segment_of_piece(int i) const = 0;
  /// The piece active at t (clamped to the first and last), from `hint`.
  virtual int piece_at(double t_s, int hint) const = 0;
  /// Sample at t from the path's start, with piece_at(t, hint); at rest before 0 and after the end.
  virtual CartesianSample eval(double t_s, int hint) const = 0;
  /// The first and the last point: the path starts and ends at rest there.
  virtual Vec3 start_point() const = 0;
  virtual Vec3 end_point() const = 0;

  /// Start time of segment s (s = segment_count() gives the duration): the start of its first piece.
  double segment_start_s(int s) const;
  /// The segment (0-based) at time t, from a piece hint; -1 for an empty path.
  int segment_at(double t_s, int hint) const;

 protected:
  MotionPath() = default;
  MotionPath(const MotionPath&) = default;
  MotionPath& operator=(const MotionPath&) = default;
  // Not virtual: a path is never owned through this interface, and so a Motion
  // stays trivially destructible (a static one registers no destructor: on the
  // microcontroller, atexit would bring in the heap).
  ~MotionPath() = default;
};

}  // namespace robotenis
