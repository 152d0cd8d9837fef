#include "controller/joint_reference.hpp"

namespace robotenis {

Status JointReference::update(TickSignals& pins) {
  pins.kinematics_ok = true;
  pins.kinematics_arm = 0;
  if (!pins.reference_valid) {
    // No reference (drives disabled): nothing to follow, nothing to feed forward.
    pins.alpha_d_rad = pins.alpha_rad;
    pins.alpha_dot_d_rad_s = Vec3::Zero();
    pins.alpha_dot_d_at_estimate_rad_s = Vec3::Zero();
    pins.rate_over_next_tick_rad_s = Vec3::Zero();
    pins.tau_d_Nm = Vec3::Zero();
    return Status::kOk;
  }
  const CartesianSample& now = pins.desired;
  const CartesianSample& lead = pins.lead;
  const Result<JointMotion> joint = kin_.inverse_motion(now.p_m, now.v_m_s, now.a_m_s2);
  const Result<JointMotion> ahead = kin_.inverse_motion(lead.p_m, lead.v_m_s, lead.a_m_s2);
  if (!joint.ok() || !ahead.ok()) {
    ++pins.counters.kinematics_failures;
    pins.kinematics_ok = false;
    pins.kinematics_arm = joint.ok() ? ahead.error().arm : joint.error().arm;
    return Status::kUnreachable;
  }
  const Result<DynamicsResult> d =
      dyn_.compute(kin_.pose_terms(lead.p_m, ahead->alpha_rad), *ahead, lead.v_m_s, lead.a_m_s2);
  pins.alpha_d_rad = joint->alpha_rad;
  // The rate estimate is the mean over the last tick, i.e. half a tick old ...
  pins.alpha_dot_d_at_estimate_rad_s = joint->alpha_dot_rad_s - 0.5 * period_ * joint->alpha_ddot_rad_s2;
  // ... and the desired rate over the coming tick, for carrying on a missing sample.
  pins.rate_over_next_tick_rad_s = joint->alpha_dot_rad_s + 0.5 * period_ * joint->alpha_ddot_rad_s2;
  pins.alpha_dot_d_rad_s = ahead->alpha_dot_rad_s;
  if (d.ok()) {
    pins.tau_d_Nm = d->tau_Nm;
  } else {
    ++pins.counters.dynamics_failures;  // keep the last torque for this tick
  }
  return d.status();
}

}  // namespace robotenis
