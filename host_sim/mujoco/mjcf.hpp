// The robot file as a MuJoCo model (MJCF), for the independent multibody
// check of the project's dynamic model (issue 11, the paper's ADAMS check).
//
// What the model is (docs/mujoco.md has the long form):
//   - world frame = the base frame (SPEC 2): z down, gravity (0, 0, +g);
//   - arm i: a body on a hinge at the motor axis M_i = R (cos th_i, sin th_i, 0),
//     axis (sin th_i, -cos th_i, 0) so that alpha_i > 0 turns the elbow down;
//     mass m_a at L_a / 2, inertia about the motor axis I_t (arm + rotor +
//     gearbox, as the robot file gives it: I_t - m_a (L_a/2)^2 about the centre);
//   - forearm i: ONE rigid thin rod (mass m_b at its middle, m_b L_b^2 / 12
//     about any axis across it, almost nothing about its own axis) on a ball
//     joint at the elbow B_i; its far end tied to the platform's joint C_i by a
//     `connect` equality (a ball joint that closes the loop);
//   - platform: a body on three slide joints (x, y, z), mass m_c: it can only
//     translate, which is what the parallelograms make it do.
// Left out: each parallelogram is one rod, so its second rod, its cross bars
// and its turning about the forearm's axis (the pair's plane follows the motor
// axis) are not there; the moments by which the parallelograms hold the
// platform's orientation are taken by the slide joints instead of the
// forearms. The project's `full` model makes the same idealisation (SPEC 4).
//
// The model is written at a home pose that closes the loops (alpha = 0 on every
// arm, the platform on the z axis), because MuJoCo takes the `connect`
// constraints as met at qpos0; the joints' `ref` make qpos the plain
// coordinates: qpos of hinge i = alpha_i, of the slides = (x, y, z).
#pragma once

#include <string>

#include <Eigen/Core>

#include "core/status.hpp"
#include "params/robot_params.hpp"

namespace robotenis::mujoco {

/// The home pose the MJCF is written at: every arm at alpha = 0, the platform
/// at (0, 0, z_home) with z_home = sqrt(L_b^2 - (R + L_a - r)^2).
/// @retval kUnreachable  the forearms cannot close the loops at alpha = 0
Result<double> home_height(const RobotParams& p);

/// Inertia of arm i about its centre of mass, about the motor axis:
/// I_t - m_a (L_a / 2)^2 [kg m^2].
double arm_central_inertia(const RobotParams& p);

/// The MJCF text of the robot.
/// @retval kInvalidArgument  I_t is smaller than m_a (L_a/2)^2 (no rigid arm has that inertia)
/// @retval kUnreachable      as home_height()
Result<std::string> generate_mjcf(const RobotParams& p);

/// Names in the MJCF (arm = 0, 1, 2).
std::string arm_body_name(int arm);      // "arm1".."arm3"
std::string forearm_body_name(int arm);  // "forearm1".."forearm3"
std::string hinge_name(int arm);         // "alpha1".."alpha3"
std::string ball_name(int arm);          // "elbow1".."elbow3"
std::string forearm_end_site(int arm);   // "forearm_end1".. (C_i on the forearm)
std::string platform_site(int arm);      // "platform_joint1".. (C_i on the platform)
inline constexpr const char* kPlatformBody = "platform";
inline constexpr const char* kSlideNames[3] = {"platform_x", "platform_y", "platform_z"};

}  // namespace robotenis::mujoco

namespace robotenis::mujoco {
/// The unit quaternion (w, x, y, z) of the shortest rotation taking +z to the unit vector `u`.
Eigen::Vector4d quat_z_to(const Eigen::Vector3d& u);
}  // namespace robotenis::mujoco
