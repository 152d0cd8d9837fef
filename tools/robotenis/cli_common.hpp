// What every robotenis subcommand shares: strict number and point parsing,
// the --robot option, and the one-line error that bad input gets.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis::tools {

/// Bad input. main() prints "robotenis: error: <what>" on stderr and exits 2.
class CliError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A finite number, or CliError naming `what` and the text.
double parse_number(const std::string& text, const std::string& what);
/// "X,Y,Z" in metres, or CliError naming `what`.
Vec3 parse_point(const std::string& text, const std::string& what);
/// A number that must be > 0.
double parse_positive(const std::string& text, const std::string& what);

/// Checks before any work that `path` (when not empty) can be written, without
/// touching an existing file's contents; CliError naming `option` otherwise.
void check_output_file(const std::string& path, const std::string& option);

/// A number in [lo, hi], or CliError naming `what` and the range.
double parse_in_range(const std::string& text, const std::string& what, double lo, double hi);

/// The robot of --robot FILE, or the reference robot when `path` is empty.
RobotParams load_robot(const std::string& path);

DynamicsModel parse_model(const std::string& text);

/// One line describing a core error; `index_name` names Error::index.
std::string describe(const Error& e, const char* index_name = "segment");

/// Builds and validates a motion from waypoints, or CliError with the segment and reason.
void build_valid_motion(const std::vector<Vec3>& waypoints, double v_max, double a_max,
                        const DeltaKinematics& kin, Motion& motion);

/// Waypoints from --motion FILE, or from --from/--to; CliError if neither or both.
std::vector<Vec3> waypoints_from_options(const std::string& motion_file, const std::string& from,
                                         const std::string& to);

}  // namespace robotenis::tools
