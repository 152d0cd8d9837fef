#include "config/robot_file.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <sstream>

#include "config/parse.hpp"
#include "config/toml_schema.hpp"
#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/codec.hpp"

namespace robotenis::config {
namespace {

constexpr double kMaxByte = 255.0;           // what a node id field holds
constexpr double kMaxUint32 = 4294967295.0;  // what the bitrate field holds
constexpr double kPercent = 100.0;

/// The keys of every section, each writing into `p` (and the CAN numbers, checked after).
Schema make_schema(RobotParams& p, double& bitrate, std::array<double, kNumArms>& node_ids) {
  return {
      {"geometry",
       {{"base_radius_m", number(p.geometry.base_radius_m)},
        {"platform_radius_m", number(p.geometry.platform_radius_m)},
        {"arm_length_m", number(p.geometry.arm_length_m)},
        {"forearm_length_m", number(p.geometry.forearm_length_m)},
        {"arm_azimuth_deg", numbers(p.geometry.arm_azimuth_rad, kDegToRad)}}},
      {"inertia",
       {{"arm_mass_kg", number(p.inertia.arm_mass_kg)},
        {"arm_motor_inertia_kgm2", number(p.inertia.arm_motor_inertia_kgm2)},
        {"forearm_mass_kg", number(p.inertia.forearm_mass_kg)},
        {"platform_mass_kg", number(p.inertia.platform_mass_kg)},
        {"gravity_mps2", number(p.inertia.gravity_mps2)}}},
      {"limits",
       {{"workspace_x_m", range(p.limits.workspace_min_m[0], p.limits.workspace_max_m[0])},
        {"workspace_y_m", range(p.limits.workspace_min_m[1], p.limits.workspace_max_m[1])},
        {"workspace_z_m", range(p.limits.workspace_min_m[2], p.limits.workspace_max_m[2])},
        {"joint_deg", range(p.limits.joint_min_rad, p.limits.joint_max_rad, kDegToRad)}}},
      {"drive",
       {{"velocity_gain_Nms_per_rad", number(p.drive.velocity_gain_Nms_per_rad)},
        {"velocity_integral_gain_Nm_per_rad", number(p.drive.velocity_integral_gain_Nm_per_rad)},
        {"gear_stiffness_Nm_per_rad", number(p.drive.gear_stiffness_Nm_per_rad)},
        {"rotor_inertia_kgm2", number(p.drive.rotor_inertia_kgm2)},
        {"gear_damping_Nms_per_rad", number(p.drive.gear_damping_Nms_per_rad)},
        {"torque_limit_Nm", number(p.drive.torque_limit_Nm)},
        {"velocity_limit_rad_s", number(p.drive.velocity_limit_rad_s)},
        {"gear_ratio", number(p.drive.gear_ratio)},
        {"encoder_counts_per_motor_rev", number(p.drive.encoder_counts_per_motor_rev)}}},
      {"control",
       {{"period_s", number(p.control_period_s)},
        {"kp_per_s", number(p.control_kp_per_s)},
        {"kd", number(p.control_kd)}}},
      {"can", {{"bitrate_bps", number(bitrate)}, {"node_ids", numbers(node_ids)}}},
  };
}

/// The CAN numbers into their integer fields. Their domain (node ids 1..127,
/// distinct; a bitrate up to 1 Mbit/s) is validate()'s to check, once.
Result<void> set_can(double bitrate, const std::array<double, kNumArms>& node_ids, RobotParams& p) {
  for (double id : node_ids) {
    if (id != std::floor(id) || id < 0 || id > kMaxByte) {
      return make_error(Status::kInvalidArgument, "can.node_ids: each id must be a whole number (a CANopen node id)");
    }
  }
  if (bitrate != std::floor(bitrate) || bitrate < 0 || bitrate > kMaxUint32) {
    return make_error(Status::kInvalidArgument, "can.bitrate_bps: expected a whole number of bit/s");
  }
  p.can.bitrate_bps = static_cast<std::uint32_t>(bitrate);
  for (std::size_t i = 0; i < node_ids.size(); ++i) p.can.node_ids[i] = static_cast<std::uint8_t>(node_ids[i]);
  return {};
}

Result<RobotParams> read_robot(const toml::table& root) {
  RobotParams p;  // starts as the reference robot
  double bitrate = p.can.bitrate_bps;
  std::array<double, kNumArms> node_ids{};
  for (std::size_t i = 0; i < node_ids.size(); ++i) node_ids[i] = p.can.node_ids[i];
  ROBOTENIS_TRY(apply_schema(root, make_schema(p, bitrate, node_ids)));
  ROBOTENIS_TRY(set_can(bitrate, node_ids, p));
  ROBOTENIS_TRY(validate(p));
  return p;
}

}  // namespace

std::uint64_t busiest_cycle_bits(const RobotParams& p) {
  std::uint64_t bits = can::frame_bits_on_wire_worst_case(canopen::encode_sync());
  for (const std::uint8_t node : p.can.node_ids) {
    bits += can::frame_bits_on_wire_worst_case(canopen::encode_rpdo1(node, canopen::Rpdo1{}));
    bits += can::frame_bits_on_wire_worst_case(canopen::encode_tpdo1(node, canopen::Tpdo1{}));
    bits += can::frame_bits_on_wire_worst_case(canopen::encode_heartbeat(node, canopen::NmtState::kOperational));
  }
  return bits;
}

Result<void> check_bus_capacity(const RobotParams& p) {
  const double bits = static_cast<double>(busiest_cycle_bits(p));
  const double capacity = static_cast<double>(p.can.bitrate_bps) * p.control_period_s;
  if (!(bits <= capacity)) {
    const double load_percent = bits / capacity * kPercent;
    return make_error(Status::kInvalidArgument,
                      "can.bitrate_bps: %u too low: a %g ms cycle takes up to %.0f bits (%.0f %%), "
                      "needs >= %.0f bit/s",
                      static_cast<unsigned>(p.can.bitrate_bps), p.control_period_s * 1e3, bits, load_percent,
                      std::ceil(bits / p.control_period_s));
  }
  return {};
}

Result<RobotParams> parse_robot_text(const std::string& text, const std::string& name) {
  ROBOTENIS_ASSIGN_OR_RETURN(const toml::table root, parse_toml_text(text, "robot file", name, kMaxRobotFileBytes));
  Result<RobotParams> p = read_robot(root);
  if (p.ok()) {
    const Result<void> bus = check_bus_capacity(*p);
    if (!bus.ok()) p = bus.error();
  }
  if (!p.ok()) return in_file(p.error(), "robot file", name);
  return p;
}

Result<RobotParams> load_robot_file(const std::string& path) {
  ROBOTENIS_ASSIGN_OR_RETURN(const std::string text, read_regular_file(path, "robot file", kMaxRobotFileBytes));
  return parse_robot_text(text, path);
}

Result<RobotParams> load_robot(const std::string& path) {
  if (path.empty()) return RobotParams{};
  return load_robot_file(path);
}

namespace {

toml::array pair(double a, double b) { return toml::array{a, b}; }

}  // namespace

std::string robot_file_text(const RobotParams& p, const std::string& header) {
  toml::array azimuth;
  for (const double a : p.geometry.arm_azimuth_rad) azimuth.push_back(a / kDegToRad);
  toml::array nodes;
  for (const std::uint8_t n : p.can.node_ids) nodes.push_back(static_cast<std::int64_t>(n));
  const Limits& l = p.limits;
  const toml::table t{
      {"geometry", toml::table{{"base_radius_m", p.geometry.base_radius_m},
                               {"platform_radius_m", p.geometry.platform_radius_m},
                               {"arm_length_m", p.geometry.arm_length_m},
                               {"forearm_length_m", p.geometry.forearm_length_m},
                               {"arm_azimuth_deg", azimuth}}},
      {"inertia", toml::table{{"arm_mass_kg", p.inertia.arm_mass_kg},
                              {"arm_motor_inertia_kgm2", p.inertia.arm_motor_inertia_kgm2},
                              {"forearm_mass_kg", p.inertia.forearm_mass_kg},
                              {"platform_mass_kg", p.inertia.platform_mass_kg},
                              {"gravity_mps2", p.inertia.gravity_mps2}}},
      {"limits", toml::table{{"workspace_x_m", pair(l.workspace_min_m[0], l.workspace_max_m[0])},
                             {"workspace_y_m", pair(l.workspace_min_m[1], l.workspace_max_m[1])},
                             {"workspace_z_m", pair(l.workspace_min_m[2], l.workspace_max_m[2])},
                             {"joint_deg", pair(l.joint_min_rad / kDegToRad, l.joint_max_rad / kDegToRad)}}},
      {"drive", toml::table{{"velocity_gain_Nms_per_rad", p.drive.velocity_gain_Nms_per_rad},
                            {"velocity_integral_gain_Nm_per_rad", p.drive.velocity_integral_gain_Nm_per_rad},
                            {"gear_stiffness_Nm_per_rad", p.drive.gear_stiffness_Nm_per_rad},
                            {"rotor_inertia_kgm2", p.drive.rotor_inertia_kgm2},
                            {"gear_damping_Nms_per_rad", p.drive.gear_damping_Nms_per_rad},
                            {"torque_limit_Nm", p.drive.torque_limit_Nm},
                            {"velocity_limit_rad_s", p.drive.velocity_limit_rad_s},
                            {"gear_ratio", p.drive.gear_ratio},
                            {"encoder_counts_per_motor_rev", p.drive.encoder_counts_per_motor_rev}}},
      {"control",
       toml::table{{"period_s", p.control_period_s}, {"kp_per_s", p.control_kp_per_s}, {"kd", p.control_kd}}},
      {"can", toml::table{{"bitrate_bps", static_cast<std::int64_t>(p.can.bitrate_bps)}, {"node_ids", nodes}}},
  };
  std::ostringstream out;
  std::istringstream lines(header);
  for (std::string line; std::getline(lines, line);) out << "# " << line << "\n";
  out << toml::toml_formatter(t) << "\n";
  return out.str();
}

Result<void> write_robot_file(const std::string& path, const RobotParams& p, const std::string& header) {
  std::ofstream f(path);
  f << robot_file_text(p, header);
  f.close();
  if (!f) return make_error(Status::kIoError, "cannot write the robot file '%s'", path.c_str());
  return {};
}

Result<void> check_model_robot(const RobotParams& robot, const RobotParams& model, const char* option) {
  struct Field {
    const char* key;
    double robot, model;
  };
  const Geometry& g = robot.geometry;
  const Geometry& h = model.geometry;
  const DriveParams& d = robot.drive;
  const DriveParams& e = model.drive;
  const Field fields[] = {
      {"geometry.base_radius_m", g.base_radius_m, h.base_radius_m},
      {"geometry.platform_radius_m", g.platform_radius_m, h.platform_radius_m},
      {"geometry.arm_length_m", g.arm_length_m, h.arm_length_m},
      {"geometry.forearm_length_m", g.forearm_length_m, h.forearm_length_m},
      {"geometry.arm_azimuth_deg[1]", g.arm_azimuth_rad[0] / kDegToRad, h.arm_azimuth_rad[0] / kDegToRad},
      {"geometry.arm_azimuth_deg[2]", g.arm_azimuth_rad[1] / kDegToRad, h.arm_azimuth_rad[1] / kDegToRad},
      {"geometry.arm_azimuth_deg[3]", g.arm_azimuth_rad[2] / kDegToRad, h.arm_azimuth_rad[2] / kDegToRad},
      {"inertia.gravity_mps2", robot.inertia.gravity_mps2, model.inertia.gravity_mps2},
      {"limits.workspace_x_m[min]", robot.limits.workspace_min_m[0], model.limits.workspace_min_m[0]},
      {"limits.workspace_x_m[max]", robot.limits.workspace_max_m[0], model.limits.workspace_max_m[0]},
      {"limits.workspace_y_m[min]", robot.limits.workspace_min_m[1], model.limits.workspace_min_m[1]},
      {"limits.workspace_y_m[max]", robot.limits.workspace_max_m[1], model.limits.workspace_max_m[1]},
      {"limits.workspace_z_m[min]", robot.limits.workspace_min_m[2], model.limits.workspace_min_m[2]},
      {"limits.workspace_z_m[max]", robot.limits.workspace_max_m[2], model.limits.workspace_max_m[2]},
      {"limits.joint_deg[min]", robot.limits.joint_min_rad / kDegToRad, model.limits.joint_min_rad / kDegToRad},
      {"limits.joint_deg[max]", robot.limits.joint_max_rad / kDegToRad, model.limits.joint_max_rad / kDegToRad},
      {"drive.velocity_gain_Nms_per_rad", d.velocity_gain_Nms_per_rad, e.velocity_gain_Nms_per_rad},
      {"drive.rotor_inertia_kgm2", d.rotor_inertia_kgm2, e.rotor_inertia_kgm2},
      {"drive.gear_damping_Nms_per_rad", d.gear_damping_Nms_per_rad, e.gear_damping_Nms_per_rad},
      {"drive.torque_limit_Nm", d.torque_limit_Nm, e.torque_limit_Nm},
      {"drive.velocity_limit_rad_s", d.velocity_limit_rad_s, e.velocity_limit_rad_s},
      {"drive.gear_ratio", d.gear_ratio, e.gear_ratio},
      {"drive.encoder_counts_per_motor_rev", d.encoder_counts_per_motor_rev, e.encoder_counts_per_motor_rev},
      {"control.period_s", robot.control_period_s, model.control_period_s},
      {"can.bitrate_bps", static_cast<double>(robot.can.bitrate_bps), static_cast<double>(model.can.bitrate_bps)},
      {"can.node_ids[1]", static_cast<double>(robot.can.node_ids[0]), static_cast<double>(model.can.node_ids[0])},
      {"can.node_ids[2]", static_cast<double>(robot.can.node_ids[1]), static_cast<double>(model.can.node_ids[1])},
      {"can.node_ids[3]", static_cast<double>(robot.can.node_ids[2]), static_cast<double>(model.can.node_ids[2])},
  };
  for (const Field& f : fields) {
    // Bit for bit: both come from the same kind of file, and a model of another robot is no model.
    if (f.robot != f.model) {  // NOLINT(clang-diagnostic-float-equal)
      return make_error(Status::kInvalidArgument,
                        "%s: %s is %.9g, the robot's is %.9g: a model may differ only in its masses and inertias, K_I "
                        "and gear stiffness",
                        option, f.key, f.model, f.robot);
    }
  }
  return {};
}

}  // namespace robotenis::config
