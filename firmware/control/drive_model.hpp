// What the controller knows of its drives beyond seed eq. (10), from the robot
// file's [drive] section: a PI velocity loop (DriveIntegral) and an elastic
// gear (GearCompliance). Both are off for the reference robot.
//
// DriveIntegral: the drive's velocity-loop integral, as the controller
// rebuilds it (SPEC section 5). Seed eq. (10) models the drive as a P loop, τ = K_V (w_ref − w),
// and the feed-forward asks for τ_d through w_ref = ... + τ_d / K_V. A real
// velocity drive is usually a PI: τ = K_V e + K_I ∫e dt, e = w_ref − w, so the
// velocity error the feed-forward leaves on purpose is integrated too and the
// drive adds K_I ∫e to the torque asked for (on the reference robot's motion,
// 2.8 mm of tracking error with K_I = 600 N m/rad; docs/realistic-plant.md).
//
// The integral needs no model: over the time the drive has been enabled,
//   ∫e dt = T Σ w_ref,j − (α − α_start),
// the references the drive has applied (those sent two ticks ago and earlier:
// a reference acts over the tick after the one it was sent in) less the way the
// encoder shaft has turned. It is carried on to the instant the command will
// act, `lead` periods ahead (ControllerConfig::feedforward_lead_periods) at the
// last tick's error, and the law is given τ_d − K_I ∫e: the drive's integral
// then delivers its share of the feed-forward instead of adding to it.
//
// Not seen: a drive's anti-windup while it saturates (its integral then stops
// growing and this one does not; identify refuses such a log for the same
// reason, and the supervisor stops a robot whose drive does not follow its
// reference), and where within a tick a drive came up (a tick's error).
// K_I = 0 (the default) does nothing and costs a branch.
#pragma once

#include <array>

#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"

namespace robotenis {

class DriveIntegral {
 public:
  DriveIntegral() = default;
  /// `integral_gain` K_I [N m/rad] (>= 0), `period_s` T, `lead_periods` as the feed-forward's.
  DriveIntegral(double integral_gain_Nm_per_rad, double period_s, double lead_periods)
      : ki_(integral_gain_Nm_per_rad), period_(period_s), lead_(lead_periods) {}

  bool active() const { return ki_ > 0.0; }

  /// Once a tick, after the read: `enabled` per axis (the drive reports its
  /// loop running; off, its integral is zero), the measured angle and the last
  /// tick's mean rate.
  void update(const std::array<bool, kNumArms>& enabled, const Vec3& alpha_rad, const Vec3& alpha_dot_rad_s);

  /// After the control task: the reference this tick sends (0 while not in closed loop).
  void sent(const Vec3& velocity_ref_rad_s);

  /// K_I ∫e at the instant this tick's command acts: the torque the drive's
  /// integral adds to K_V e. [N m]
  const Vec3& torque_Nm() const { return torque_; }

 private:
  double ki_ = 0.0;
  double period_ = 0.0;
  double lead_ = 0.0;
  Vec3 sum_ = Vec3::Zero();          // T Σ w_ref over the applied references
  Vec3 start_ = Vec3::Zero();        // the angle when the drive came up
  Vec3 sent_last_ = Vec3::Zero();    // sent in the last tick (acting over this one)
  Vec3 sent_before_ = Vec3::Zero();  // sent two ticks ago (acted over the last)
  std::array<bool, kNumArms> up_{};
  Vec3 torque_ = Vec3::Zero();
};

/// GearCompliance: the gear's wind-up under the motion's torque. The encoder is
/// on the motor, so through a gear of stiffness k (DriveParams::gear_stiffness_Nm_per_rad)
/// it reads the arm's angle plus τ/k. The law is given the motor angle that puts
/// the arm on its reference, α_d + τ_d/k, and the rates plus τ̇_d/k (τ_d's
/// change over the last tick). The static wind-up only: the gear's play and its
/// resonance are not modelled (docs/realistic-plant.md). k = 0 (the default) is
/// a rigid gear and does nothing.
class GearCompliance {
 public:
  GearCompliance() = default;
  GearCompliance(double stiffness_Nm_per_rad, double period_s)
      : compliance_(stiffness_Nm_per_rad > 0.0 ? 1.0 / stiffness_Nm_per_rad : 0.0), period_(period_s) {}

  bool active() const { return compliance_ > 0.0; }

  /// The wind-up τ_d/k [rad] and its rate [rad/s] for this tick's τ_d; `follow` false
  /// (not in closed loop) forgets the last τ_d, so the rate starts at 0.
  void update(bool follow, const Vec3& tau_d_Nm);
  const Vec3& windup_rad() const { return windup_; }
  const Vec3& windup_rate_rad_s() const { return rate_; }

 private:
  double compliance_ = 0.0;  // 1/k
  double period_ = 0.0;
  bool have_last_ = false;
  Vec3 windup_ = Vec3::Zero();
  Vec3 rate_ = Vec3::Zero();
};

}  // namespace robotenis
