// Delta kinematics, SPEC sections 2 and 4: closed-form inverse (elbow-out) and
// forward (intersection of three spheres) position kinematics, the velocity and
// acceleration relations, a conditioning measure, and the workspace and joint
// limit checks. Pure functions of the pose; no allocation.
#pragma once

#include <array>

#include <Eigen/Core>

#include "core/status.hpp"
#include "params/robot_params.hpp"

namespace robotenis {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// Per-arm vectors at a pose (p, alpha), shared by kinematics and dynamics.
struct PoseTerms {
  std::array<Vec3, kNumArms> d;          // [m] C_i - B_i, along forearm i
  std::array<Vec3, kNumArms> e;          // [m/rad] dB_i / d alpha_i
  std::array<Vec3, kNumArms> de_da;      // [m/rad^2] d e_i / d alpha_i
  std::array<double, kNumArms> d_dot_e;  // [m^2/rad] d_i . e_i (zero at an arm singularity)
};

/// Joint-space motion: angles, rates, accelerations.
struct JointMotion {
  Vec3 alpha_rad = Vec3::Zero();
  Vec3 alpha_dot_rad_s = Vec3::Zero();
  Vec3 alpha_ddot_rad_s2 = Vec3::Zero();
};

/// How far a pose is from the singularities; 1 is ideal, 0 is singular.
struct Conditioning {
  double inverse_condition = 0.0;           // sigma_min / sigma_max of J = d p / d alpha
  std::array<double, kNumArms> arm_sine{};  // |d_i . e_i| / (|d_i| |e_i|): arm-forearm alignment
};

class DeltaKinematics {
 public:
  /// Below this inverse condition number of J a pose counts as near-singular.
  /// The reference workspace box stays above 0.2 (tests/test_kinematics.cpp).
  static constexpr double kMinInverseCondition = 0.05;
  /// Below this |sin| of the arm-forearm angle an arm counts as stretched out
  /// (or folded), whatever the other arms do; the ratio above cannot see all
  /// three stretching together. The reference box stays above 0.72.
  static constexpr double kMinArmSine = 0.1;

  explicit DeltaKinematics(const RobotParams& params);

  /// Elbow-out inverse kinematics, reachability only (no limit checks).
  /// @retval kUnreachable       `arm` = the arm that cannot reach p
  /// @retval kInvalidArgument   p is not finite
  Result<Vec3> inverse(const Vec3& p_m) const;

  /// Inverse kinematics with every check a setpoint must pass: workspace box,
  /// reachability, joint limits and conditioning.
  /// @retval kInvalidArgument, kOutsideWorkspace, kUnreachable, kJointLimit, kNearSingular
  Result<Vec3> inverse_checked(const Vec3& p_m) const;

  /// Forward kinematics: the platform position for arm angles alpha (the
  /// intersection of the three spheres below the base, larger z).
  /// @retval kUnreachable      the spheres do not meet (forearms too short)
  /// @retval kNearSingular     the sphere centres are (nearly) collinear
  /// @retval kInvalidArgument  alpha is not finite
  Result<Vec3> forward(const Vec3& alpha_rad) const;

  /// Elbow B_i for arm i at angle alpha_i [m].
  Vec3 elbow(int arm, double alpha_rad) const;
  /// Platform joint C_i for platform position p [m].
  Vec3 platform_joint(int arm, const Vec3& p_m) const;

  PoseTerms pose_terms(const Vec3& p_m, const Vec3& alpha_rad) const;

  /// Joint rates from the platform velocity: alpha_dot_i = d_i . p_dot / (d_i . e_i).
  Vec3 joint_velocity(const PoseTerms& t, const Vec3& p_dot_m_s) const;
  /// Joint accelerations (SPEC section 4, step 1).
  Vec3 joint_acceleration(const PoseTerms& t, const Vec3& p_dot_m_s, const Vec3& alpha_dot_rad_s,
                          const Vec3& p_ddot_m_s2) const;
  /// Platform velocity from the joint rates: solves d_i . p_dot = (d_i . e_i) alpha_dot_i.
  Vec3 cartesian_velocity(const PoseTerms& t, const Vec3& alpha_dot_rad_s) const;

  /// Inverse kinematics of a whole Cartesian motion sample (reachability only).
  /// @retval kUnreachable, kInvalidArgument as inverse()
  Result<JointMotion> inverse_motion(const Vec3& p_m, const Vec3& p_dot_m_s, const Vec3& p_ddot_m_s2) const;
  /// The same, and the pose terms it computed on the way (pose_terms(p, alpha),
  /// for the conditioning and the dynamics of the same sample); `terms` is
  /// written only on success.
  Result<JointMotion> inverse_motion(const Vec3& p_m, const Vec3& p_dot_m_s, const Vec3& p_ddot_m_s2,
                                     PoseTerms& terms) const;

  Conditioning conditioning(const PoseTerms& t) const;
  /// A lower bound of conditioning(t).inverse_condition from a few products,
  /// no eigenvalues: with M = J^T J, lambda_min / lambda_max >= 4 det(M) / tr(M)^3
  /// (lambda_mid lambda_max <= (tr/2)^2 and lambda_max <= tr), where det(M) and
  /// tr(M) follow from the forearm vectors d_i (J^-1 = D^-1 A, A's rows the d_i).
  double inverse_condition_bound(const PoseTerms& t) const;

  /// @retval kOutsideWorkspace  `what` names the axis and the bound
  Result<void> check_workspace(const Vec3& p_m) const;
  /// @retval kJointLimit  `arm` = the first arm out of its limits
  Result<void> check_joint_limits(const Vec3& alpha_rad) const;
  /// @retval kNearSingular  `arm` = the stretched arm, or 0 for the whole pose
  Result<void> check_conditioning(const PoseTerms& t) const;

  const RobotParams& params() const { return params_; }

 private:
  Result<JointMotion> inverse_motion_impl(const Vec3& p_m, const Vec3& p_dot_m_s, const Vec3& p_ddot_m_s2,
                                          PoseTerms* out) const;

  RobotParams params_;
  std::array<double, kNumArms> cos_theta_{};
  std::array<double, kNumArms> sin_theta_{};
};

}  // namespace robotenis
