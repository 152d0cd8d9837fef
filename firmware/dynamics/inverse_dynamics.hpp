// Inverse dynamics of the Delta robot with the forearms' inertia, by Lagrange
// multipliers (SPEC section 4, the seed's eqs. 1-9): the three x, y, z
// equations give the multipliers lambda_i, the three alpha equations then give
// the actuator torques.
//
// Every forearm model is one kinetic energy of the same shape,
//   T_b = 1/2 m_b (k_BB |v_B|^2 + 2 k_BC v_B.v_C + k_CC |v_C|^2),
// with (k_BB, k_BC, k_CC) = (1/3, 1/6, 1/3) for the uniform rod (`full`),
// (1/2, 0, 1/2) for half the mass at each end (`lumped`), and m_b = 0 for
// `massless`. The potential energy has the forearm's centre of mass at its
// middle in all three.
#pragma once

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"

namespace robotenis {

enum class DynamicsModel : std::uint8_t { kFull, kLumped, kMassless };

const char* to_string(DynamicsModel m);
/// Parses "full", "lumped" or "massless". @retval kInvalidArgument otherwise.
Status parse_dynamics_model(const char* text, DynamicsModel& out);

struct DynamicsResult {
  Vec3 tau_Nm = Vec3::Zero();  // actuator torques, joint side, positive drives alpha up (downward)
  Vec3 lambda = Vec3::Zero();  // [N/m] Lagrange multipliers of f_i = |C_i - B_i|^2 - L_b^2
};

class InverseDynamics {
 public:
  InverseDynamics(const RobotParams& params, DynamicsModel model);

  /// Torques and multipliers for a consistent state: `t` from pose_terms(p, alpha),
  /// `joint` the joint motion matching (p_dot, p_ddot).
  /// @retval kNearSingular  the forearm directions are (nearly) coplanar: lambda is undefined
  Result<DynamicsResult> compute(const PoseTerms& t, const JointMotion& joint, const Vec3& p_dot_m_s,
                                 const Vec3& p_ddot_m_s2) const;

  /// Convenience: inverse kinematics of (p, p_dot, p_ddot), then compute().
  /// @retval kUnreachable, kInvalidArgument, kNearSingular
  Result<DynamicsResult> compute(const DeltaKinematics& kin, const Vec3& p_m, const Vec3& p_dot_m_s,
                                 const Vec3& p_ddot_m_s2) const;

  DynamicsModel model() const { return model_; }

 private:
  RobotParams params_;
  DynamicsModel model_;
  double mb_ = 0.0;    // forearm mass in the kinetic energy [kg]
  double k_bb_ = 0.0;  // kinetic-energy coefficients of the forearm model
  double k_bc_ = 0.0;
  double k_cc_ = 0.0;
};

}  // namespace robotenis
