// Which gains the position loop stands: the linearised loop of a joint, closed
// through the velocity-servo drive, the transport delay and the rate
// estimator, tested for stability (Schur-Cohn) over the robot's range of joint
// inertia with a stated robustness.
//
// The loop of one joint (SPEC section 5, the DrivePort timing contract):
//   drive     J alpha'' = K_V (u - alpha'),  u held over a tick (continuous
//             inside it): exact zero-order-hold discretisation with
//             a = exp(-T K_V / J),  tau_m = J / K_V,
//               alpha[k+1] = alpha[k] + b1 w[k] + b2 u_applied[k],
//               w[k+1]     = a w[k] + (1 - a) u_applied[k],
//             b1 = tau_m (1 - a),  b2 = T - b1.
//   delay     the command computed at tick k acts from tick k+1:
//             u_applied[k] = u[k-1].
//   estimator the rate is the mean over the last tick,
//             w_hat[k] = (alpha[k] - alpha[k-1]) / T.
//   law       u[k] = -Kp alpha[k] - Kd w_hat[k]  (deviations from the
//             reference: the feed-forward terms, the desired rate and
//             tau_d / K_V, are inputs to the loop and do not move its poles).
// Characteristic polynomial (degree 4):
//   z^2 (z - 1)(z - a) + g ((Kp + Kd/T) z - Kd/T)(b2 z + b1 (1 - a) - a b2) = 0
// with g = 1 for the loop itself and g = the gain margin for the robustness.
//
// Three joints: M(q) alpha'' = K_V (u - alpha') with the joint-space mass
// matrix M (symmetric, positive definite) and the same law on each joint
// decouples along M's eigenvectors, one loop per eigenvalue. The inertia range
// is the range of those eigenvalues over a grid of the workspace box, from the
// firmware's own inverse dynamics (the full forearm model).
//
// An elastic gear (the robot file's drive.gear_stiffness_Nm_per_rad with its
// rotor_inertia_kgm2 and gear_damping_Nms_per_rad): the drive turns the rotor
// J_r, a spring k with damper c joins it to the rest of the joint's inertia,
// J - J_r, and the encoder reads the rotor. The same delay, estimator and law
// on the rotor's angle; the loop's exact ZOH discretisation (a matrix
// exponential) closed with them is a 6 x 6 matrix, whose characteristic
// polynomial (Faddeev-LeVerrier) is tested as above. J_r I and k I are the same
// on every joint, so this decouples along M's eigenvectors as the rigid loop
// does. It adds the rotor's mode to the rigid loop's check: K_d's delayed
// damping on the light rotor is what rings against a stiff gear. A gain must
// pass both.
//
// Not in the model: the torque and velocity limits (a saturated loop is no
// longer linear: the analysis holds for small deviations), encoder
// quantisation, friction (which only damps), the velocity-dependent terms.
#pragma once

#include <array>

#include "control/control_law.hpp"
#include "core/status.hpp"
#include "params/robot_params.hpp"

namespace robotenis {

/// The range of the joint-space mass matrix's eigenvalues [kg m^2].
struct JointInertiaRange {
  double min_kgm2 = 0.0;
  double max_kgm2 = 0.0;
};

/// Grid points per axis of the workspace box for the inertia range.
inline constexpr int kInertiaGridPoints = 9;

/// The eigenvalues of M over a kInertiaGridPoints^3 grid of the workspace box
/// (points without inverse kinematics are skipped).
/// @retval kUnreachable  no point of the grid is reachable
Result<JointInertiaRange> joint_inertia_range(const RobotParams& params);

/// The joint-space mass matrix with the platform at `p_m` (elbow-out, at
/// rest), from the full inverse dynamics: column j is the torque that gives
/// alpha_ddot = e_j without gravity.
/// @retval the kinematics' or the dynamics' error
Result<Mat3> joint_mass_matrix(const RobotParams& params, const Vec3& p_m);

/// The loop's characteristic polynomial: degree 4, leading coefficient first.
inline constexpr int kLoopDegree = 4;
using LoopPolynomial = std::array<double, kLoopDegree + 1>;

/// The default robustness (see LoopRobustness).
inline constexpr double kDefaultInertiaLow = 0.5;
inline constexpr double kDefaultInertiaHigh = 1.5;
inline constexpr double kDefaultGainMargin = 1.25;

/// What "stable" must mean for a gain to be accepted.
struct LoopRobustness {
  /// The loop must be stable for every inertia from low x the model's
  /// smallest eigenvalue to high x its largest (an arm heavier or lighter
  /// than its data sheet, a racket or none).
  double inertia_low = kDefaultInertiaLow;
  double inertia_high = kDefaultInertiaHigh;
  /// ... and stay stable with its loop gain multiplied by this (a drive whose
  /// K_V is off, a gear ratio or encoder scale slightly wrong).
  double gain_margin = kDefaultGainMargin;
};

/// All roots of c[0] z^n + ... + c[n] strictly inside the unit circle
/// (Schur-Cohn recursion), n <= kLoopDegree; c[0] != 0.
bool schur_stable(const LoopPolynomial& c, int degree);

/// The characteristic polynomial above, leading coefficient first.
LoopPolynomial loop_polynomial(double inertia_kgm2, double kp_per_s, double kd, double velocity_gain_Nms_per_rad,
                               double period_s, double loop_gain);

/// The linearised loop of one joint of inertia `inertia_kgm2` with `gain` x
/// (Kp, Kd) is stable.
bool loop_stable(double inertia_kgm2, double kp_per_s, double kd, double velocity_gain_Nms_per_rad, double period_s,
                 double gain);

/// An elastic gear between the drive and the arm, joint side; rigid unless rotor and stiffness are > 0.
struct GearAxis {
  double rotor_inertia_kgm2 = 0.0;
  double stiffness_Nm_per_rad = 0.0;
  double damping_Nms_per_rad = 0.0;
  bool elastic() const { return rotor_inertia_kgm2 > 0.0 && stiffness_Nm_per_rad > 0.0; }
};

/// The loop of one joint of whole inertia `inertia_kgm2` (the rotor's included; the arm's side
/// at least 1 % of the rotor's) through the elastic gear `gear`, with `gain` x (Kp, Kd), is stable.
bool two_mass_loop_stable(const GearAxis& gear, double inertia_kgm2, double kp_per_s, double kd,
                          double velocity_gain_Nms_per_rad, double period_s, double gain);

/// The accepted values of one gain (the other fixed): [lo, hi], or empty.
struct GainInterval {
  bool empty = true;
  double lo = 0.0;
  double hi = 0.0;
};

/// The loop and what it must stand: checks gains against it.
class LoopStability {
 public:
  LoopStability() = default;
  LoopStability(const JointInertiaRange& model, const LoopRobustness& robustness, double velocity_gain_Nms_per_rad,
                double period_s, const GearAxis& gear = GearAxis{})
      : model_(model), robust_(robustness), kv_(velocity_gain_Nms_per_rad), period_(period_s), gear_(gear) {}

  /// Stable, with the robustness, for every inertia of the widened range.
  bool accepts(double kp_per_s, double kd) const;
  /// Stable (gain 1) for every inertia of the model's own range: the boundary
  /// the robot itself would show.
  bool nominally_stable(double kp_per_s, double kd) const;
  /// The accepted Kp with this Kd, and Kd with this Kp (the first accepted
  /// run from 0 up: damping may make a Kp stable only above some Kd).
  GainInterval kp_range(double kd) const;
  GainInterval kd_range(double kp_per_s) const;
  /// Their upper ends (0 if none).
  double max_kp_per_s(double kd) const;
  double max_kd(double kp_per_s) const;

  /// @retval kInvalidArgument  a gain outside what the loop stands: the error
  ///         names the gain, its value, the bound (at the other gain) and why
  Result<void> check(const ControlGains& gains) const;

  const JointInertiaRange& model() const { return model_; }
  const LoopRobustness& robustness() const { return robust_; }
  const GearAxis& gear() const { return gear_; }

 private:
  bool stable_over(double lo, double hi, double kp, double kd, double gain) const;

  JointInertiaRange model_{};
  LoopRobustness robust_{};
  double kv_ = 0.0;
  double period_ = 0.0;
  GearAxis gear_{};
};

/// The LoopStability of a robot: its inertia range, its drives, its period, and its gear when the
/// robot file gives the rotor's inertia with the stiffness.
Result<LoopStability> make_loop_stability(const RobotParams& params, const LoopRobustness& robustness = {});

}  // namespace robotenis
