// The supervision of where the robot went, from the measured angles alone (no
// plant truth): the platform by forward kinematics against the workspace box,
// the arms against their joint limits. It keeps the largest excursion of a
// run, so that a program on the robot can tell a limit touched (the box
// widened by the margin, or a joint limit) from a stop that stayed inside.
#pragma once

#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"

namespace robotenis {

class ExcursionMonitor {
 public:
  ExcursionMonitor() = default;
  ExcursionMonitor(const RobotParams& params, double workspace_margin_m)
      : kin_(params), limits_(params.limits), margin_(workspace_margin_m) {}

  /// How far p lies outside the box [m]: the largest distance past a face (< 0: inside, by that much).
  static double outside_box_m(const Limits& limits, const Vec3& p_m);
  /// How far the farthest arm lies beyond its joint limits [rad] (< 0: inside).
  static double beyond_joint_limits_rad(const Limits& limits, const Vec3& alpha_rad);

  /// One measurement. @return false if the angles have no forward kinematics (counted by the caller).
  bool update(const Vec3& alpha_rad);

  double max_workspace_excursion_m() const { return box_m_; }
  double max_joint_excursion_rad() const { return joint_rad_; }
  /// Beyond the box + margin, or beyond a joint limit, at least once.
  bool limit_touched() const { return box_m_ > margin_ || joint_rad_ > 0.0; }

 private:
  DeltaKinematics kin_{RobotParams{}};
  Limits limits_{};
  double margin_ = 0.0;
  double box_m_ = 0.0;
  double joint_rad_ = 0.0;
};

}  // namespace robotenis
