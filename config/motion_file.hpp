// Motions: the waypoint file format of motion-tabletennis.csv ('#' comment
// lines, a header line "x,y,z", then one waypoint in metres a line), the
// built-in table-tennis motion, and a motion built and validated from waypoints.
#pragma once

#include <string>
#include <vector>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis::config {

/// The largest motion file read [bytes]: 256 waypoints take under 20 KB; the
/// rest of the room is for comments.
inline constexpr std::size_t kMaxMotionFileBytes = 1U << 20U;

/// The waypoints of the file at `path`, a regular file of at most
/// kMaxMotionFileBytes with at most Motion::kMaxWaypoints waypoints; the error
/// names the file and line.
Result<std::vector<Vec3>> load_motion_file(const std::string& path);
/// The same from text already in memory; `name` is used in messages.
Result<std::vector<Vec3>> parse_motion_text(const std::string& text, const std::string& name);

/// The table-tennis benchmark motion shipped with the project (tools/data/motion-tabletennis.csv).
const std::string& builtin_tabletennis_motion_text();
/// The waypoints of the file at `path`, or of the built-in motion when `path` is empty.
Result<std::vector<Vec3>> load_waypoints(const std::string& path);

/// Builds `motion` through `waypoints` and validates it against the robot
/// (validate_motion); "motion rejected: <reason>" with the segment otherwise.
/// The programs build their motions with config::build_motion (motion_request.hpp),
/// which adds pass-through planning, the torque margin and time scaling.
Result<void> build_valid_motion(const std::vector<Vec3>& waypoints, double v_max, double a_max,
                                const DeltaKinematics& kin, Motion& motion);

}  // namespace robotenis::config
