// Identification of the robot's dynamic parameters from a logged run
// (`robotenis identify`): the inverse dynamics is linear in a few base
// parameters, so the torques the drives gave are a regressor times them, and
// least squares on a run finds them.
//
//   tau_i(t) = sum_k Y_ik(q, q_dot, q_ddot) theta_k   (+ B alpha_dot_i + C sgn(alpha_dot_i))
//
// theta = (I_t, m_a, m_b, m_c): the arm's inertia about the motor axis with the
// rotor, the arm's mass (its centre at L_a / 2), the forearm's and the
// platform's; optionally the joints' viscous and Coulomb friction B, C. The
// regressor's columns are the project's inverse dynamics (`full`, the forearms'
// inertia with Lagrange multipliers) differenced in each parameter: the model
// is linear in them, which the tests check to rounding.
//
// The signals: the platform's path from the measured angles (forward
// kinematics), zero-phase smoothed and differentiated by a Savitzky-Golay
// filter (a quintic fitted over a symmetric window: no lag). The torques: by
// default from the velocity references, as the drive makes them (seed eq. 10):
// over the tick a reference drives, the mean torque is K_V (reference - the
// angle's step / period), exactly, which pairs with the motion at the tick's
// middle; or the drives' own torque samples (biased: a sample is the torque at
// one instant of a tick whose torque jumps at each new reference). Rows where
// a drive is at its torque limit are left out. Two-pass weighted least
// squares: the first pass's residual variance of each arm weights the second.
//
// What the robot file says of the drives beyond eq. (10) is taken in: a PI
// drive (drive.velocity_integral_gain_Nm_per_rad) adds K_I times its integral,
// T x the references applied less the shaft's turn, up to a constant per arm
// that the fit takes as three more parameters (drive_integral_offset1..3_Nm);
// a PI drive that reached its torque limit held its integral, which the log
// cannot show, so such a log is refused. An elastic gear
// (drive.gear_stiffness_Nm_per_rad) puts the arm at the motor's angle less the
// wind-up τ/k. Against the realistic plant the angles' noise (the sample's
// jitter) wants a wider window than the default 8 ms: 30 ms finds the masses
// within 1 % (tests/test_identify.cpp).
// Host code (Eigen, allocation allowed).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"

namespace robotenis::tools {

/// The columns of a log that identification reads (robotenis sim --log writes them all).
struct IdentifyLog {
  double period_s = 0.0;                         // the rows' spacing (uniform)
  std::vector<int> state;                        // ControllerState (2: running)
  std::vector<std::array<double, 3>> alpha_rad;  // alpha1..3, measured
  std::vector<std::array<double, 3>> tau_Nm;     // torque1..3: the drives' torque (empty if absent)
  std::vector<std::array<double, 3>> vel_ref;    // vel_ref1..3: the velocity references (empty if absent)
};

/// The log of `path` (CSV with a header line; other columns are ignored).
/// @retval kInvalidArgument  no such column (named), a cell that is not a number (line, column),
///                           rows not evenly spaced in t (line), fewer rows than a filter window
/// @retval kIoError          the file cannot be read
Result<IdentifyLog> read_identify_log(const std::string& path);
/// The same from the CSV text; `name` is used in messages.
Result<IdentifyLog> parse_identify_log(const std::string& text, const std::string& name);

enum class TorqueSource : std::uint8_t {
  kVelocity,  // the mean torque of each tick from the velocity references (vel_ref1..3) and K_V
  kDrive,     // the drives' torque samples (torque1..3)
};

struct IdentifyOptions {
  TorqueSource torque = TorqueSource::kVelocity;
  bool friction = false;  // also B and C
  /// Also the drives' K_I (a PI velocity loop, the same on the three; the robot file's is then
  /// ignored): the torque of each tick is K_V's part, and K_I times the drive's integral, which
  /// the log gives up to a constant per arm, is fitted with those constants. The velocity
  /// references only (TorqueSource::kVelocity). The masses are then fitted again with the K_I
  /// found, so that the saturation check and an elastic gear's wind-up see the whole torque (in
  /// the first fit they see K_V's part only); K_I is the last of `params`.
  bool drive_integral = false;
  /// Also the gears' stiffness k (the same on the three; the robot file's is then ignored). The
  /// wind-up tau/k moves the arms' angles, so k is not a column of the regressor: the fit is made
  /// at stiffnesses 1e3..1e7 N m/rad a quarter decade apart and rigid, then refined (golden
  /// section on log k to 0.5 %) around the one that leaves the least residual; its standard
  /// error is the residual's curvature there. A gear with play reads softer than its spring
  /// (the realistic plant's 1e5 N m/rad with 2 arcmin: about 4.5e4): an effective stiffness,
  /// which is what the controller's GearCompliance needs. Appended to `params` (0: rigid fit best).
  bool gear_stiffness = false;
  /// Half the Savitzky-Golay window, in rows (the window is 2 h + 1 rows), and the degree of its
  /// polynomial: 8 rows and 5 at 1 kHz identify a noise-free plant's masses to 0.1 %.
  int half_window = 8;
  int degree = 5;
  /// With TorqueSource::kVelocity: the rows between a reference's row and the tick it drives
  /// (1: the drive latches it at the next SYNC, as CiA 402's cyclic modes and the simulated drives do).
  int command_delay_rows = 1;
  /// Coulomb friction's sign, regularised as the plant's: tanh(alpha_dot / eps). [rad/s]
  double coulomb_smoothing_rad_s = 0.01;
};

/// One identified parameter.
struct IdentifiedParam {
  std::string name;  // the robot file's key (inertia.arm_mass_kg, ...) or friction_viscous_Nms_per_rad, ...
  double value = 0.0;
  double std_error = 0.0;  // from the residuals and (Y^T W Y)^-1
};

struct Identification {
  std::vector<IdentifiedParam> params;
  /// The condition number of the regressor with its columns scaled to unit norm.
  double condition_number = 0.0;
  std::size_t samples = 0;                  // rows used (each three equations)
  std::array<double, 3> rms_residual_Nm{};  // per arm, after the fit
  std::array<double, 3> rms_torque_Nm{};    // per arm, of the torques fitted
  RobotParams robot{};                      // the base robot with the identified masses and inertias
};

/// Identifies the parameters of `base` (its geometry, gravity and K_V are known) from `log`.
/// @retval kInvalidArgument  bad options, too few usable rows, a regressor without full rank
///                           (the motion does not excite a parameter: which one), or identified
///                           values that are no robot (named; e.g. a negative mass)
Result<Identification> identify(const RobotParams& base, const IdentifyLog& log, const IdentifyOptions& options);

/// An excitation motion inside the workspace (waypoints for a motion file): moves along and
/// across each axis, up and down at the corners of the box, so that inertia, gravity and the
/// platform's mass each shape the torques. Every point is in the workspace shrunk by `margin`.
std::vector<Vec3> excitation_waypoints(const RobotParams& p, double margin = 0.1);

}  // namespace robotenis::tools
