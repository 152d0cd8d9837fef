// An independent reference model of the Delta robot for the core's unit tests.
//
// It shares nothing with firmware/ but the parameter struct and the model enum:
// its own geometry from SPEC section 2, its own inverse kinematics (the tangent
// half-angle quadratic, both roots), and inverse dynamics by the principle of
// virtual power (d'Alembert) instead of Lagrange multipliers:
//
//   sum_i tau_i da_i = sum over every mass element dm of (dm a - dm g z^) . dv
//                      + sum_i (I_t alpha_ddot_i - 1/2 m_a g L_a cos alpha_i) da_i
//
// for every virtual joint velocity da (unit vectors), with the consistent
// virtual platform velocity dp = J da (d_i . (dp - e_i da_i) = 0) and the
// virtual velocity (1 - s) e_i da_i + s dp of the forearm point at s in [0, 1].
// A forearm is a list of mass points along the rod: three Gauss-Legendre nodes
// for the uniform rod (exact: the integrand is quadratic in s), half the mass
// at each end for the lumped model, none for the massless one.
#pragma once

#include <array>

#include <Eigen/Core>

#include "dynamics/inverse_dynamics.hpp"
#include "params/robot_params.hpp"

namespace reference {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using robotenis::DynamicsModel;
using robotenis::RobotParams;

/// Unit vector of arm i's vertical half-plane, (cos theta_i, sin theta_i, 0).
Vec3 radial(const RobotParams& p, int arm);
/// B_i(alpha) [m].
Vec3 elbow(const RobotParams& p, int arm, double alpha_rad);
/// dB_i/dalpha [m/rad].
Vec3 elbow_tangent(const RobotParams& p, int arm, double alpha_rad);
/// d2B_i/dalpha2 [m/rad^2].
Vec3 elbow_curvature(const RobotParams& p, int arm, double alpha_rad);
/// C_i(p) [m].
Vec3 platform_joint(const RobotParams& p, int arm, const Vec3& p_m);

/// Both inverse-kinematics roots of one arm, from
/// (k + a) t^2 - 2 z t + (k - a) = 0 with t = tan(alpha / 2).
struct ArmRoots {
  bool reachable = false;
  double discriminant = 0.0;   // z^2 + a^2 - k^2 [m^2]; < 0: unreachable, 0: arm and forearm aligned
  double alpha_out_rad = 0.0;  // root with the larger R + L_a cos(alpha): elbow out
  double alpha_in_rad = 0.0;   // the other root
};
ArmRoots arm_roots(const RobotParams& p, int arm, const Vec3& p_m);

/// A full kinematic state of the robot, computed by the reference alone.
struct State {
  Vec3 p_m = Vec3::Zero();
  Vec3 v_m_s = Vec3::Zero();
  Vec3 a_m_s2 = Vec3::Zero();
  Vec3 alpha_rad = Vec3::Zero();
  Vec3 alpha_dot_rad_s = Vec3::Zero();
  Vec3 alpha_ddot_rad_s2 = Vec3::Zero();
  std::array<Vec3, 3> d{};        // C_i - B_i
  std::array<Vec3, 3> e{};        // dB_i/dalpha_i
  std::array<Vec3, 3> e2{};       // d2B_i/dalpha_i^2
  std::array<Vec3, 3> v_elbow{};  // velocity of B_i
  std::array<Vec3, 3> a_elbow{};  // acceleration of B_i
};

/// Reference state from (p, p_dot, p_ddot): elbow-out angles, then the rates
/// from the rigid-forearm conditions d.(v_C - v_B) = 0 and its time derivative.
/// Returns false if an arm cannot reach p.
bool solve_state(const RobotParams& p, const Vec3& p_m, const Vec3& v_m_s, const Vec3& a_m_s2, State& out);

/// J = d p / d alpha at the state: column k is the platform velocity for a unit
/// rate of arm k, from d_i . (dp - e_i da_i) = 0.
Mat3 jacobian(const State& s);

/// One mass point of a forearm: position s along the rod (0 at B, 1 at C).
struct MassPoint {
  double s = 0.0;
  double mass_kg = 0.0;
};
struct ForearmMasses {
  std::array<MassPoint, 3> points{};
  int count = 0;
};
ForearmMasses forearm_masses(const RobotParams& p, DynamicsModel model);

/// Actuator torques by virtual power.
Vec3 virtual_power_torques(const RobotParams& p, DynamicsModel model, const State& s);

/// The forearm's inertial-and-gravity load shared out to its ends by virtual
/// power: Q_B = sum m (1 - s)(a(s) - g z^), Q_C = sum m s (a(s) - g z^).
/// The forces on forearm i at its ends are F_B = Q_B - mu d, F_C = Q_C + mu d
/// for some scalar mu (the axial force the rod alone cannot fix).
Vec3 rod_load_at_elbow(const RobotParams& p, DynamicsModel model, const State& s, int arm);
Vec3 rod_load_at_platform(const RobotParams& p, DynamicsModel model, const State& s, int arm);

/// Kinetic and potential energy written out per SPEC section 4 (not by the
/// mass points): the rod's T = m_b/6 (|v_B|^2 + v_B.v_C + |v_C|^2) for `full`,
/// m_b/4 (|v_B|^2 + |v_C|^2) for `lumped`, 0 for `massless` (which drops the
/// forearm from V too).
double kinetic_energy(const RobotParams& p, DynamicsModel model, const State& s);
double potential_energy(const RobotParams& p, DynamicsModel model, const State& s);

}  // namespace reference
