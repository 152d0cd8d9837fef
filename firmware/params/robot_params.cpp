#include "params/robot_params.hpp"

#include <cmath>

namespace robotenis {
namespace {

// A forearm shorter than a tenth of the arm leaves no usable workspace.
constexpr double kMinForearmToArmRatio = 0.1;
// [s] The slowest control period the controller is tuned for.
constexpr double kMaxControlPeriod_s = 0.1;

bool finite(double v) { return std::isfinite(v); }

Error bad(const char* what, double value) { return Error{Status::kInvalidArgument, 0, what, value, 0.0}; }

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
  const DriveParams& d = p.drive;
  if (!finite(d.velocity_gain_Nms_per_rad) || d.velocity_gain_Nms_per_rad <= 0.0)
    return bad("drive.velocity_gain_Nms_per_rad must be > 0", d.velocity_gain_Nms_per_rad);
  if (!finite(d.torque_limit_Nm) || d.torque_limit_Nm <= 0.0)
    return bad("drive.torque_limit_Nm must be > 0", d.torque_limit_Nm);
  if (!finite(d.velocity_limit_rad_s) || d.velocity_limit_rad_s <= 0.0)
    return bad("drive.velocity_limit_rad_s must be > 0", d.velocity_limit_rad_s);
  if (!finite(d.gear_ratio) || d.gear_ratio <= 0.0) return bad("drive.gear_ratio must be > 0", d.gear_ratio);
  if (!finite(d.encoder_counts_per_motor_rev) || d.encoder_counts_per_motor_rev < 1.0)
    return bad("drive.encoder_counts_per_motor_rev must be >= 1", d.encoder_counts_per_motor_rev);
  if (!finite(p.control_period_s) || p.control_period_s <= 0.0 || p.control_period_s > kMaxControlPeriod_s)
    return bad("control.period_s must be in (0, 0.1]", p.control_period_s);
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

}  // namespace robotenis
