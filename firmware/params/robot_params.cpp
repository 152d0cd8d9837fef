#include "params/robot_params.hpp"

#include <cmath>

namespace robotenis {
namespace {

// A forearm shorter than a tenth of the arm leaves no usable workspace.
constexpr double kMinForearmToArmRatio = 0.1;
// [s] The control periods the controller accepts, a decade either side of the
// reference 1 ms: below 0.1 ms no drive bus closes a cycle (seven frames take
// 0.68 ms at 1 Mbit/s), above 10 ms the 1 kHz tuning of the loop no longer holds.
constexpr double kMinControlPeriod_s = kMinControlPeriodValue_s;
constexpr double kMaxControlPeriod_s = kMaxControlPeriodValue_s;
/// The largest value of a 32-bit CiA 402 object (0x60FF target velocity, 0x6064 position).
constexpr double kMaxInt32 = 2147483647.0;

bool finite(double v) { return std::isfinite(v); }

Error bad(const char* what, double value) { return Error{Status::kInvalidArgument, 0, what, value, 0.0}; }

/// The drive's numbers, and that its counts fit the 32-bit CiA 402 objects.
Result<void> validate_drive(const RobotParams& p) {
  const DriveParams& d = p.drive;
  if (!finite(d.velocity_gain_Nms_per_rad) || d.velocity_gain_Nms_per_rad <= 0.0)
    return bad("drive.velocity_gain_Nms_per_rad must be > 0", d.velocity_gain_Nms_per_rad);
  if (!finite(d.velocity_integral_gain_Nm_per_rad) || d.velocity_integral_gain_Nm_per_rad < 0.0)
    return bad("drive.velocity_integral_gain_Nm_per_rad must be >= 0", d.velocity_integral_gain_Nm_per_rad);
  if (!finite(d.gear_stiffness_Nm_per_rad) || d.gear_stiffness_Nm_per_rad < 0.0)
    return bad("drive.gear_stiffness_Nm_per_rad must be >= 0", d.gear_stiffness_Nm_per_rad);
  if (!finite(d.rotor_inertia_kgm2) || d.rotor_inertia_kgm2 < 0.0)
    return bad("drive.rotor_inertia_kgm2 must be >= 0", d.rotor_inertia_kgm2);
  if (!finite(d.gear_damping_Nms_per_rad) || d.gear_damping_Nms_per_rad < 0.0)
    return bad("drive.gear_damping_Nms_per_rad must be >= 0", d.gear_damping_Nms_per_rad);
  if ((d.rotor_inertia_kgm2 > 0.0 || d.gear_damping_Nms_per_rad > 0.0) && !(d.gear_stiffness_Nm_per_rad > 0.0))
    return bad("drive.rotor_inertia_kgm2 and gear_damping_Nms_per_rad need drive.gear_stiffness_Nm_per_rad",
               d.rotor_inertia_kgm2);
  if (d.rotor_inertia_kgm2 > 0.0 && d.rotor_inertia_kgm2 >= p.inertia.arm_motor_inertia_kgm2)
    return bad("drive.rotor_inertia_kgm2 must be below inertia.arm_motor_inertia_kgm2 (I_t holds it)",
               d.rotor_inertia_kgm2);
  if (!finite(d.torque_limit_Nm) || d.torque_limit_Nm <= 0.0)
    return bad("drive.torque_limit_Nm must be > 0", d.torque_limit_Nm);
  if (!finite(d.velocity_limit_rad_s) || d.velocity_limit_rad_s <= 0.0)
    return bad("drive.velocity_limit_rad_s must be > 0", d.velocity_limit_rad_s);
  if (!finite(d.gear_ratio) || d.gear_ratio <= 0.0) return bad("drive.gear_ratio must be > 0", d.gear_ratio);
  if (!finite(d.encoder_counts_per_motor_rev) || d.encoder_counts_per_motor_rev < 1.0)
    return bad("drive.encoder_counts_per_motor_rev must be >= 1", d.encoder_counts_per_motor_rev);
  // Motor counts per joint radian; the target velocity (0x60FF, counts/s) at the
  // velocity limit and the position (0x6064, counts) over the joint range must
  // be 32-bit integers.
  const double counts_per_rad = d.encoder_counts_per_motor_rev * d.gear_ratio / (2.0 * kPi);
  const double counts_s = counts_per_rad * d.velocity_limit_rad_s;
  if (!(counts_s <= kMaxInt32))
    return Error{Status::kInvalidArgument, 0,
                 "drive.encoder_counts_per_motor_rev x gear_ratio: counts/s at drive.velocity_limit_rad_s overflow "
                 "the 32-bit target velocity 0x60FF",
                 counts_s, kMaxInt32};
  const Limits& l = p.limits;
  const double reach = std::fmax(std::fabs(l.joint_min_rad), std::fabs(l.joint_max_rad));
  if (!(counts_per_rad * reach <= kMaxInt32))
    return Error{Status::kInvalidArgument, 0,
                 "drive.encoder_counts_per_motor_rev x gear_ratio: counts over limits.joint_deg overflow the "
                 "32-bit position actual 0x6064",
                 counts_per_rad * reach, kMaxInt32};
  return Error{};
}

/// A period that the drives' interpolation period 0x60C2 carries: n x 10^k s
/// with n in 1..255 and k in -6..0 (CiA 402).
bool interpolation_period_representable(double period_s) {
  constexpr int kIndexMin = -6;
  constexpr double kUnitsMax = 255.0;
  constexpr double kDecimal = 10.0;
  constexpr double kRelativeTolerance = 1e-9;
  double scale = 1.0;
  for (int idx = 0; idx >= kIndexMin; --idx, scale /= kDecimal) {
    const double units = period_s / scale;
    const double r = std::nearbyint(units);
    if (r >= 1.0 && r <= kUnitsMax && std::fabs(units - r) <= kRelativeTolerance * r) return true;
  }
  return false;
}

Result<void> validate_timing_and_bus(const RobotParams& p) {
  if (!finite(p.control_period_s) || p.control_period_s < kMinControlPeriod_s ||
      p.control_period_s > kMaxControlPeriod_s)
    return Error{Status::kInvalidArgument, 0, "control.period_s must be in [0.0001, 0.01] s", p.control_period_s,
                 p.control_period_s < kMinControlPeriod_s ? kMinControlPeriod_s : kMaxControlPeriod_s};
  if (!interpolation_period_representable(p.control_period_s))
    return bad("control.period_s must be n x 10^k s (n 1..255), as the drives' 0x60C2 carries it", p.control_period_s);
  if (!finite(p.control_kp_per_s) || p.control_kp_per_s < 0.0)
    return bad("control.kp_per_s must be >= 0 [1/s]", p.control_kp_per_s);
  if (!finite(p.control_kd) || p.control_kd < 0.0) return bad("control.kd must be >= 0", p.control_kd);
  if (p.can.bitrate_bps == 0 || p.can.bitrate_bps > kMaxCanBitrate_bps)
    return bad("can.bitrate_bps must be in (0, 1e6]", static_cast<double>(p.can.bitrate_bps));
  for (int i = 0; i < kNumArms; ++i) {
    const std::uint8_t id = p.can.node_ids[static_cast<std::size_t>(i)];
    if (id < kMinCanNodeId || id > kMaxCanNodeId) return bad("can.node_ids must be in 1..127", id);
    for (int j = 0; j < i; ++j) {
      if (p.can.node_ids[static_cast<std::size_t>(j)] == id) return bad("can.node_ids must be distinct", id);
    }
  }
  return Error{};
}

}  // namespace

Result<void> validate(const RobotParams& p) {
  const Geometry& g = p.geometry;
  if (!finite(g.base_radius_m) || g.base_radius_m <= 0.0)
    return bad("geometry.base_radius_m must be > 0", g.base_radius_m);
  if (!finite(g.platform_radius_m) || g.platform_radius_m < 0.0)
    return bad("geometry.platform_radius_m must be >= 0", g.platform_radius_m);
  if (!finite(g.arm_length_m) || g.arm_length_m <= 0.0) return bad("geometry.arm_length_m must be > 0", g.arm_length_m);
  if (!finite(g.forearm_length_m) || g.forearm_length_m <= g.arm_length_m * kMinForearmToArmRatio)
    return bad("geometry.forearm_length_m must be > 0.1 L_a", g.forearm_length_m);
  for (double a : g.arm_azimuth_rad) {
    if (!finite(a)) return bad("geometry.arm_azimuth_deg must be finite", a);
  }
  const Inertia& m = p.inertia;
  if (!finite(m.arm_mass_kg) || m.arm_mass_kg < 0.0) return bad("inertia.arm_mass_kg must be >= 0", m.arm_mass_kg);
  if (!finite(m.arm_motor_inertia_kgm2) || m.arm_motor_inertia_kgm2 <= 0.0)
    return bad("inertia.arm_motor_inertia_kgm2 must be > 0", m.arm_motor_inertia_kgm2);
  if (!finite(m.forearm_mass_kg) || m.forearm_mass_kg < 0.0)
    return bad("inertia.forearm_mass_kg must be >= 0", m.forearm_mass_kg);
  if (!finite(m.platform_mass_kg) || m.platform_mass_kg <= 0.0)
    return bad("inertia.platform_mass_kg must be > 0", m.platform_mass_kg);
  if (!finite(m.gravity_mps2) || m.gravity_mps2 < 0.0) return bad("inertia.gravity_mps2 must be >= 0", m.gravity_mps2);
  const Limits& l = p.limits;
  for (std::size_t k = 0; k < 3; ++k) {
    if (!finite(l.workspace_min_m[k]) || !finite(l.workspace_max_m[k]) ||
        l.workspace_min_m[k] >= l.workspace_max_m[k]) {
      return bad("limits.workspace_*_m must be finite with min < max", l.workspace_min_m[k]);
    }
  }
  if (l.workspace_min_m[2] <= 0.0)
    return bad("limits.workspace_z_m must lie below the base (z > 0)", l.workspace_min_m[2]);
  if (!finite(l.joint_min_rad) || !finite(l.joint_max_rad) || l.joint_min_rad >= l.joint_max_rad ||
      l.joint_min_rad <= -kPi || l.joint_max_rad >= kPi) {
    return bad("limits.joint_deg must be finite with -180 < min < max < 180", l.joint_min_rad);
  }
  ROBOTENIS_TRY(validate_drive(p));
  return validate_timing_and_bus(p);
}

}  // namespace robotenis
