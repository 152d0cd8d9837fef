// Every parameter of the robot, declared once, in SI units, with the
// reference robot (shared/robotenis/reference-robot.toml) as the default.
// Plain data: filled at start-up (from a TOML file by tools/, or left at the
// defaults), validated once, then passed by const reference. Never read from
// storage inside a tick.
#pragma once

#include <array>
#include <cstdint>

#include "core/status.hpp"

namespace robotenis {

inline constexpr int kNumArms = 3;
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;

/// CANopen node ids (CiA 301) run from 1 to 127.
inline constexpr std::uint8_t kMinCanNodeId = 1;
inline constexpr std::uint8_t kMaxCanNodeId = 127;
/// [bit/s] The fastest CAN bit rate (CiA 301).
inline constexpr std::uint32_t kMaxCanBitrate_bps = 1'000'000;
/// [s] The control periods validate() accepts (a decade either side of 1 ms).
/// The control law's default gains (ControlGains, a robot file without [control] kp_per_s, kd),
/// tuned on the reference robot in the simulation.
inline constexpr double kDefaultKp_per_s = 400.0;
inline constexpr double kDefaultKd = 2.0;
inline constexpr double kMinControlPeriodValue_s = 1e-4;
inline constexpr double kMaxControlPeriodValue_s = 1e-2;

// The defaults below are the reference robot's data sheet: the robot
// parameters that every other number of the firmware is named after.
// NOLINTBEGIN(readability-magic-numbers)

struct Geometry {
  double base_radius_m = 0.200;      // R, base centre to motor axis
  double platform_radius_m = 0.045;  // r, platform centre to forearm joint
  double arm_length_m = 0.400;       // L_a
  double forearm_length_m = 0.800;   // L_b
  std::array<double, kNumArms> arm_azimuth_rad{0.0, 120.0 * kDegToRad, 240.0 * kDegToRad};
};

struct Inertia {
  double arm_mass_kg = 0.70;              // m_a, centre of mass at L_a / 2
  double arm_motor_inertia_kgm2 = 0.060;  // I_t, arm + rotor + gearbox about the motor axis
  double forearm_mass_kg = 1.315;         // m_b, uniform rod
  double platform_mass_kg = 1.000;        // m_c, platform + racket
  double gravity_mps2 = 9.81;             // along +z (z points down)
};

struct Limits {
  std::array<double, 3> workspace_min_m{-0.30, -0.30, 0.60};  // x, y, z
  std::array<double, 3> workspace_max_m{0.30, 0.30, 0.90};
  double joint_min_rad = -35.0 * kDegToRad;
  double joint_max_rad = 88.0 * kDegToRad;
};

struct DriveParams {
  double velocity_gain_Nms_per_rad = 30.0;  // K_V, seed eq. (10), joint side
  // K_I of the drive's velocity loop when it is a PI, joint side [N m/rad]; 0 = seed eq. (10)'s
  // P loop. The controller then takes the drive's integral into its feed-forward (DriveIntegral).
  double velocity_integral_gain_Nm_per_rad = 0.0;
  // Torsional stiffness of the gear, joint side [N m/rad]; 0 = rigid. The motor
  // encoder then reads the arm's angle plus the gear's wind-up (GearCompliance).
  double gear_stiffness_Nm_per_rad = 0.0;
  // With a stiffness: the rotor's (and gearbox's) share of I_t, joint side [kg m^2], and the
  // gear's damping [N m s/rad]. Given the rotor, the loop-stability check models the axis as
  // two masses on that spring (LoopStability); 0 = not given: the check takes the gear as rigid.
  double rotor_inertia_kgm2 = 0.0;
  double gear_damping_Nms_per_rad = 0.0;
  double torque_limit_Nm = 150.0;      // joint side
  double velocity_limit_rad_s = 15.0;  // joint side
  double gear_ratio = 10.0;            // motor : joint
  double encoder_counts_per_motor_rev = 131072.0;
};

struct CanParams {
  std::uint32_t bitrate_bps = kMaxCanBitrate_bps;
  std::array<std::uint8_t, kNumArms> node_ids{1, 2, 3};
};

struct RobotParams {
  Geometry geometry;
  Inertia inertia;
  Limits limits;
  DriveParams drive;
  double control_period_s = 0.001;
  // The control law's gains as tuned for this robot ([control] kp_per_s, kd), the defaults of
  // ControlGains; a program's --kp / --kd override them. A robot with a compliant gear needs a
  // lower Kd (1, docs/realistic-plant.md): the robot file is where the board's firmware finds it.
  double control_kp_per_s = kDefaultKp_per_s;
  double control_kd = kDefaultKd;
  CanParams can;
};
// NOLINTEND(readability-magic-numbers)

/// Checks that every parameter is finite and in its physical domain
/// (lengths and masses positive, L_b > |R - r|, limits ordered, ...), and that
/// the rest of the system can represent it: the control period in
/// [kMinControlPeriodValue_s, kMaxControlPeriodValue_s], encoder counts whose
/// velocity at the drive limit and whose position over the joint range fit the
/// 32-bit CiA 402 objects, CAN node ids 1..127 and distinct. (Whether the bus
/// bitrate carries the cyclic frames is checked where the frames are known:
/// config::check_bus_capacity.)
/// @retval kOk               the parameters are usable
/// @retval kInvalidArgument  `what` names the first bad parameter
Result<void> validate(const RobotParams& p);

}  // namespace robotenis
