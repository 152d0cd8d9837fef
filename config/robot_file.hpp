// Robots: the format of reference-robot.toml read into RobotParams. Keys that
// are absent keep the reference robot's value; unknown keys, wrong types and
// out-of-domain values are errors that name the file and the key.
#pragma once

#include <string>

#include "core/status.hpp"
#include "params/robot_params.hpp"

namespace robotenis::config {

/// The robot of the file at `path`, validated (validate()).
Result<RobotParams> load_robot_file(const std::string& path);
/// The robot of --robot FILE, or the reference robot when `path` is empty.
Result<RobotParams> load_robot(const std::string& path);

}  // namespace robotenis::config
