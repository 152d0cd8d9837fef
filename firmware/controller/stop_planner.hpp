// The deceleration of a stop re-anchored at the measured state (StopRamp):
// the controller's default stop deceleration, or more where the workspace
// box's face lies closer along the direction of travel, up to what the drives'
// torque allows there.
//
//   needed  a = v0^2 / (2 (d - v0 x 2 T))  to end within the box widened by
//           half the margin, where d is the distance from p0 along v0 to that
//           face and 2 T the reaction (the rate estimate is half a tick old,
//           the command acts a tick later);
//   allowed the largest a whose inverse-dynamics torque at (p0, v0, -a dir)
//           stays within kTorqueShare of the drive's limit on every arm (the
//           rest is for the feedback).
//   chosen  max(stop_decel, min(needed, allowed)). `fits` says whether the
//           needed one was allowed: if not, the stop will end outside the box
//           + margin and the controller reports it.
#pragma once

#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"
#include "trajectory/path_stop.hpp"

namespace robotenis {

/// The share of a drive's torque limit a re-anchored stop may plan to use.
inline constexpr double kStopTorqueShare = 0.7;
/// Never plan above this [m/s^2] (30 g): beyond it the linear loop saturates.
inline constexpr double kMaxStopRampDecel_m_s2 = 300.0;

class StopPlanner {
 public:
  StopPlanner() = default;
  StopPlanner(const RobotParams& params, double stop_decel_m_s2, double workspace_margin_m);

  struct Plan {
    StopRamp ramp{};
    double needed_m_s2 = 0.0;   // to end within the box + margin / 2
    double allowed_m_s2 = 0.0;  // by the torque
    bool fits = true;           // needed <= allowed
  };
  /// The stop from the platform at p0 moving at v0.
  Plan plan(const Vec3& p0_m, const Vec3& v0_m_s) const;

  /// Distance from p along the unit vector dir to the face of the box widened by `widen_m`.
  double distance_to_face_m(const Vec3& p_m, const Vec3& dir, double widen_m) const;

 private:
  double torque_limited_decel(const Vec3& p0_m, const Vec3& v0_m_s, const Vec3& dir) const;

  DeltaKinematics kin_{RobotParams{}};
  InverseDynamics dyn_{RobotParams{}, DynamicsModel::kFull};
  Limits limits_{};
  double torque_limit_Nm_ = 0.0;
  double period_s_ = 0.0;
  double stop_decel_ = 1.0;
  double margin_ = 0.0;
};

}  // namespace robotenis
