// Reads a motion in the format of motion-tabletennis.csv: '#' comment lines,
// a header line "x,y,z", then one waypoint (metres) a line.
#pragma once

#include <string>
#include <vector>

#include "kinematics/kinematics.hpp"

namespace robotenis::tools {

/// @return true and fills `out`; false with `error` naming the file and line otherwise.
bool load_motion_file(const std::string& path, std::vector<Vec3>& out, std::string& error);
/// The same from text already in memory; `name` is used in messages.
bool parse_motion_text(const std::string& text, const std::string& name, std::vector<Vec3>& out, std::string& error);

/// The table-tennis benchmark motion shipped with the project (tools/data/motion-tabletennis.csv).
const std::string& builtin_tabletennis_motion_text();

}  // namespace robotenis::tools
