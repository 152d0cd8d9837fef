// The joint-space control law that turns the desired motion into velocity
// references for the velocity-servo drives (SPEC section 5). A plain library in
// the PX4 sense: update(input) -> output, no scheduling, no I/O, no state
// beyond the gains.
//
// Forms (the choice is a parameter):
//   kFfpd     seed eq. (11), literal:  w = Kp (a_d - a) + Kd (w_d - w) + tau_d / K_V
//   kFfpdVel  eq. (11) plus the desired velocity: w_ref of kFfpd + w_ff. With the
//             drive's tau = K_V (w_ref - w) this cancels the drive's own -K_V w,
//             so a perfect model and Kp = Kd = 0 track exactly.
//   kPdVel    PD with the desired velocity, no model: Kp (a_d - a) + Kd (w_d - w) + w_ff.
//   kPd       plain PD, no feed-forward at all: Kp (a_d - a) + Kd (w_d - w).
// (w = alpha_dot, a = alpha.) The reference is clamped to the drive velocity limit.
// w_d is the desired rate at the instant the estimate w stands for; w_ff (and
// tau_d) the desired rate (torque) at the instant the command will act. With no
// delays to compensate they are the same number.
#pragma once

#include <array>
#include <cstdint>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"

namespace robotenis {

enum class ControlForm : std::uint8_t { kFfpd, kFfpdVel, kPdVel, kPd };

const char* to_string(ControlForm f);
/// Parses "ffpd", "ffpd-vel", "pd-vel" or "pd". @retval kInvalidArgument otherwise.
Status parse_control_form(const char* text, ControlForm& out);

// The default gains, kDefaultKp_per_s and kDefaultKd, are the robot parameters' (params/robot_params.hpp).

struct ControlGains {
  ControlForm form = ControlForm::kFfpdVel;
  // Defaults tuned on the reference robot in the simulation. Their bounds
  // follow from the loop's stability (control/loop_stability.hpp).
  double kp_per_s = kDefaultKp_per_s;  // [1/s] position gain, alpha error to velocity reference
  double kd = kDefaultKd;              // [-] velocity-error gain; damps the position loop
  // K_V (for tau_d / K_V) and the clamp of the reference are the drives' own:
  // ControlLaw::make takes them from RobotParams::drive, their one owner.
};

struct ControlInput {
  Vec3 alpha_d_rad = Vec3::Zero();
  Vec3 alpha_dot_d_rad_s = Vec3::Zero();   // desired rate, for the Kd term
  Vec3 alpha_dot_ff_rad_s = Vec3::Zero();  // desired rate, feed-forward (kFfpdVel, kPd)
  Vec3 tau_d_Nm = Vec3::Zero();
  Vec3 alpha_rad = Vec3::Zero();        // measured / estimated
  Vec3 alpha_dot_rad_s = Vec3::Zero();  // estimated
};

struct ControlOutput {
  Vec3 velocity_ref_rad_s = Vec3::Zero();  // @return [rad/s] joint-side velocity references
  std::array<bool, kNumArms> clamped{};    // the reference hit the velocity limit
};

class ControlLaw {
 public:
  /// The law of `gains` for the drives `drive` (their K_V and velocity limit).
  /// How large the gains may be depends on the robot and the period: the
  /// controller checks them against LoopStability (control/loop_stability.hpp).
  /// @retval kInvalidArgument  a gain is negative or not finite, or K_V / limit not > 0
  static Result<ControlLaw> make(const ControlGains& gains, const DriveParams& drive);
  ControlLaw() = default;

  ControlOutput update(const ControlInput& in) const;
  const ControlGains& gains() const { return gains_; }
  double velocity_gain_Nms_per_rad() const { return velocity_gain_Nms_per_rad_; }
  double velocity_limit_rad_s() const { return velocity_limit_rad_s_; }

 private:
  ControlGains gains_{};
  double velocity_gain_Nms_per_rad_ = DriveParams{}.velocity_gain_Nms_per_rad;
  double velocity_limit_rad_s_ = DriveParams{}.velocity_limit_rad_s;
};

}  // namespace robotenis
