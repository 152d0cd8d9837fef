// The paper's Figs. 4 and 5 with MuJoCo in ADAMS's place: along a motion,
// every control period, the torques MuJoCo needs to follow it beside those of
// the project's inverse dynamics with each forearm model (full, lumped,
// massless); the largest difference as % of MuJoCo's peak torque.
#pragma once

#include <array>
#include <vector>

#include "core/status.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "host_sim/mujoco/mujoco_robot.hpp"
#include "trajectory/motion_path.hpp"

namespace robotenis::mujoco {

inline constexpr std::array<DynamicsModel, 3> kModels{DynamicsModel::kFull, DynamicsModel::kLumped,
                                                      DynamicsModel::kMassless};

struct TorqueSample {
  double t_s = 0.0;
  Vec3 p_m = Vec3::Zero();
  Vec3 tau_mujoco_Nm = Vec3::Zero();
  std::array<Vec3, 3> tau_model_Nm{};  // in the order of kModels
};

struct ModelGap {
  DynamicsModel model = DynamicsModel::kFull;
  double max_diff_Nm = 0.0;       // max over samples and arms of |tau_model - tau_mujoco|
  double max_diff_percent = 0.0;  // the same, % of peak_mujoco_Nm
};

struct TorqueComparison {
  std::vector<TorqueSample> samples;
  double peak_mujoco_Nm = 0.0;  // max over samples and arms of |tau_mujoco|
  std::array<ModelGap, 3> gaps{};
  LoopResiduals worst_loops;          // the worst of every sample
  double worst_force_residual = 0.0;  // [N or N m]
};

/// Samples at k * period_s and at the motion's end, as `robotenis dynamics` does.
/// @retval the inverse kinematics' or dynamics' error, with the time
Result<TorqueComparison> compare_torques(MujocoRobot& robot, const RobotParams& params, const MotionPath& motion,
                                         double period_s);

}  // namespace robotenis::mujoco
