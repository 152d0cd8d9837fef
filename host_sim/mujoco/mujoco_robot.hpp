// The robot's MJCF loaded into MuJoCo, and MuJoCo's inverse dynamics of a
// state of the closed-loop robot (issue 11 section 1).
//
// A state (p, p_dot, p_ddot with the arms' alpha, alpha_dot, alpha_ddot) sets
// every coordinate of the model consistently with the closed loops: the arms'
// hinges, the platform's slides, and the forearms' ball joints from the rod
// directions u_i = (C_i - B_i) / L_b, with the rods' angular velocity
// u x u_dot and acceleration u x u_ddot (no spin about their own axis).
// MuJoCo's kinematics then checks that the loops are closed (the `connect`
// points coincide in position, velocity and acceleration: the residuals).
//
// The torques: mj_inverse with the constraints switched off gives the
// generalized forces M qacc + c(q, qdot) - g(q) of the open tree (15 dofs);
// they must equal B tau + J^T f, with B the three actuated hinges and J the
// 9 x 15 Jacobian of the three `connect` points (mj_jac); this 15 x 12 system
// is solved by least squares. Its residual is what the rest of the model (the
// forearms' spin) cannot balance, and is reported. (MuJoCo's own inverse with
// the constraints on would give the forces of its soft constraints, which do
// not hold a consistent closed-loop motion exactly.)
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"

struct mjModel_;
struct mjData_;

namespace robotenis::mujoco {

/// How well a state meets the closed loops, by MuJoCo's kinematics (max over the arms).
struct LoopResiduals {
  double position_m = 0.0;         // |forearm end - platform joint|
  double velocity_m_s = 0.0;       // of their velocities
  double acceleration_m_s2 = 0.0;  // of their accelerations
};

struct InverseResult {
  Vec3 tau_Nm = Vec3::Zero();   // the actuated hinges' torques MuJoCo needs
  Vec3 loop_force_N[kNumArms];  // the connect forces on the forearms' ends (world frame)
  double force_residual = 0.0;  // max |B tau + J^T f - qfrc_inverse| [N or N m]
  LoopResiduals loops;
};

class MujocoRobot {
 public:
  /// Generates the MJCF of `params` and loads it (from memory, MuJoCo's VFS).
  /// @retval kInvalidArgument  the MJCF cannot be made or MuJoCo refuses it (its message)
  static Result<std::unique_ptr<MujocoRobot>> load(const RobotParams& params);
  ~MujocoRobot();
  MujocoRobot(const MujocoRobot&) = delete;
  MujocoRobot& operator=(const MujocoRobot&) = delete;

  /// Sets qpos, qvel, qacc of the closed-loop state (see above) and runs MuJoCo's kinematics.
  void set_state(const Vec3& p_m, const Vec3& p_dot_m_s, const Vec3& p_ddot_m_s2, const JointMotion& joint);
  /// MuJoCo's inverse dynamics of the state set last.
  InverseResult inverse();

  /// Forward kinematics by MuJoCo's model alone: the arms held at alpha, the
  /// other coordinates moved (Gauss-Newton on the `connect` residuals, from the
  /// home pose) until the loops close; returns the platform position.
  /// @retval kUnreachable  the loops did not close (residual above 1e-12 m after the iterations)
  Result<Vec3> forward_kinematics(const Vec3& alpha_rad);

  /// The model's total mass (every body but the world) [kg].
  double total_mass() const;
  /// World position of a body's frame or of a site, after the last kinematics.
  Vec3 body_position(const std::string& body) const;
  Vec3 site_position(const std::string& site) const;
  /// Generalized forces of the state set last, constraints off: the open tree's M qacc + c - g.
  const double* open_tree_forces() const;
  int nv() const;
  int nq() const;

  const mjModel_* model() const { return m_; }
  /// The model to change options on (the plant engine turns the loop constraints on).
  mjModel_* model() { return m_; }
  mjData_* data() { return d_; }
  const std::string& mjcf() const { return mjcf_; }

 private:
  MujocoRobot(const RobotParams& params, std::string mjcf, mjModel_* m, mjData_* d);
  void index_model();
  LoopResiduals loop_residuals();

  RobotParams params_;
  std::string mjcf_;
  mjModel_* m_ = nullptr;
  mjData_* d_ = nullptr;
  int hinge_dof_[kNumArms]{};
  int hinge_qpos_[kNumArms]{};
  int ball_dof_[kNumArms]{};
  int ball_qpos_[kNumArms]{};
  int slide_dof_[3]{};
  int slide_qpos_[3]{};
  int forearm_body_[kNumArms]{};
  int platform_body_ = -1;
  int end_site_[kNumArms]{};
  int platform_site_[kNumArms]{};
  Eigen::Matrix3d home_rot_[kNumArms];  // the forearm's frame in its arm's frame at home
};

}  // namespace robotenis::mujoco
