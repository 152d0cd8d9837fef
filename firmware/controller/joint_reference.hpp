// The dynamics task: the desired joint motion of the tick (inverse kinematics of
// the desired Cartesian sample) and the feed-forward torque at the lead instant
// (inverse dynamics of the lead sample). A pose without inverse kinematics is
// reported (kinematics_ok = false) and the last joint reference kept; the
// sequencer stops the robot.
//
// Reads:  reference_valid, desired, lead, alpha_rad.
// Writes: alpha_d_rad, alpha_dot_d_rad_s, alpha_dot_d_at_estimate_rad_s,
//         rate_over_next_tick_rad_s, tau_d_Nm, kinematics_ok, kinematics_arm,
//         counters.kinematics_failures, counters.dynamics_failures.
#pragma once

#include "controller/tick_signals.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"

namespace robotenis {

class JointReference {
 public:
  JointReference() = default;
  JointReference(const RobotParams& params, DynamicsModel model)
      : kin_(params), dyn_(params, model), period_(params.control_period_s) {}

  /// @retval kUnreachable  no inverse kinematics of the desired pose
  /// @retval the dynamics' error (the last torque is kept)
  Status update(TickSignals& pins);

 private:
  DeltaKinematics kin_{RobotParams{}};
  InverseDynamics dyn_{RobotParams{}, DynamicsModel::kFull};
  double period_ = 0.0;
};

}  // namespace robotenis
