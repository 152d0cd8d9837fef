// Robots: the format of reference-robot.toml read into RobotParams. Keys that
// are absent keep the reference robot's value; unknown keys, wrong types and
// out-of-domain values are errors that name the file and the key.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/status.hpp"
#include "params/robot_params.hpp"

namespace robotenis::config {

/// The largest robot file read [bytes]; the reference robot takes under 2 KB.
inline constexpr std::size_t kMaxRobotFileBytes = std::size_t{64} * 1024U;

/// The robot of the file at `path` (a regular file of at most
/// kMaxRobotFileBytes), validated: validate() and check_bus_capacity().
Result<RobotParams> load_robot_file(const std::string& path);
/// The same from the text of a robot file; `name` is used in messages.
Result<RobotParams> parse_robot_text(const std::string& text, const std::string& name);

/// The bits on the wire of the busiest cycle the drive bus can have: the
/// codec's three RPDO1, SYNC and three TPDO1, with the three heartbeats in the
/// same cycle, each frame at its worst-case stuffing.
std::uint64_t busiest_cycle_bits(const RobotParams& p);
/// That cycle fits in one control period at the bus's bitrate:
/// busiest_cycle_bits <= can.bitrate_bps x control.period_s; otherwise an error
/// naming can.bitrate_bps with the load and the lowest bitrate that would do.
Result<void> check_bus_capacity(const RobotParams& p);
/// The robot of --robot FILE, or the reference robot when `path` is empty.
Result<RobotParams> load_robot(const std::string& path);

/// The robot as a robot file's text (every key of reference-robot.toml, numbers to 17 digits),
/// after the comment lines `header` (each line prefixed with "# "). parse_robot_text reads it back
/// to the same RobotParams.
std::string robot_file_text(const RobotParams& p, const std::string& header);
/// robot_file_text into the file at `path`.
/// @retval kIoError  the file cannot be written (the message names it)
Result<void> write_robot_file(const std::string& path, const RobotParams& p, const std::string& header);

/// A model of `robot` for the controller's feed-forward (e.g. identified from a log): the same
/// robot in everything but its masses and inertias (inertia.arm_mass_kg, arm_motor_inertia_kgm2,
/// forearm_mass_kg, platform_mass_kg), the drives' K_I (drive.velocity_integral_gain_Nm_per_rad)
/// and the gears' stiffness (drive.gear_stiffness_Nm_per_rad), which are what a model gets wrong
/// and an identification corrects (identify --drive-integral --gear-stiffness), and the control
/// gains ([control] kp_per_s, kd: the controller's own);
/// gravity, geometry, limits, the rest of the drives, period and bus are the robot's own.
/// @retval kInvalidArgument  another field differs: the message names `option`, the key and both values
Result<void> check_model_robot(const RobotParams& robot, const RobotParams& model, const char* option);

}  // namespace robotenis::config
