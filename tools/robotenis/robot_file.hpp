// Reads a robot in the format of reference-robot.toml into RobotParams.
// Keys that are absent keep the reference robot's value; unknown keys, wrong
// types and out-of-domain values are errors that name the key.
#pragma once

#include <string>

#include "params/robot_params.hpp"

namespace robotenis::tools {

/// @return true and fills `out` on success; false with `error` (one line) otherwise.
bool load_robot_file(const std::string& path, RobotParams& out, std::string& error);

}  // namespace robotenis::tools
