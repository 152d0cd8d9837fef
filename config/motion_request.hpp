// The motion a program's options ask for, in one place for every program
// (robotenis sim, dynamics, check; robotenis-fw):
//   --motion FILE            the waypoints (the built-in table-tennis motion without it)
//   --vmax V --amax A        the speed and acceleration limits
//   --pass-through           through the interior waypoints without stopping
//                            (planning/pass_through_motion.hpp); rest to rest without it
//   --torque-margin M        the share of the drives' torque a motion may need (default 0.9)
//   --time-scale auto        slow what the drives cannot fly instead of refusing it
// The motion is built, checked against the robot (validate_path: workspace,
// joints, conditioning, joint rates, and the torque with its margin) and kept
// in a MotionStore, whose storage the program owns.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "params/robot_params.hpp"
#include "planning/pass_through_motion.hpp"
#include "planning/time_scale.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis::config {

struct MotionRequest {
  std::string file;           // "" = the built-in table-tennis motion
  std::string vmax = "4";     // [m/s], as typed
  std::string amax = "98.1";  // [m/s^2], as typed
  bool pass_through = false;
  std::string torque_margin = "0.9";
  std::string time_scale = "off";  // "off": an infeasible motion is refused; "auto": slowed
};

/// The storage of the motion a program flies (about 190 kB: allocate it once, e.g. with make_unique).
struct MotionStore {
  static constexpr int kPieces = pass_through_pieces_for(Motion::kMaxWaypoints);
  Motion rest_to_rest;
  std::array<PlannedPiece, kPieces> pieces{};
  PassThroughMotion pass_through{pieces.data(), kPieces};
  std::vector<Vec3> waypoints;
  PassThroughLimits limits{};  // of the pass-through plan, after any time scaling
  TimeScaleReport scaling{};   // what --time-scale auto slowed (factor 1 everywhere otherwise)
  const MotionPath* path = nullptr;
};

/// Builds the motion of `request` into `store` (slowed with --time-scale auto)
/// without checking it against the robot: for `robotenis check`, which reports
/// on a motion whatever its verdict. `store.path` is the motion.
Result<void> prepare_motion(const MotionRequest& request, const RobotParams& params, MotionStore& store);
/// The checks build_motion() makes, with the request's torque margin.
Result<void> check_motion(const MotionRequest& request, const RobotParams& params, const MotionStore& store);

/// The same through `waypoints` given by the caller (request.file is not read).
Result<void> build_motion_from_waypoints(const MotionRequest& request, const std::vector<Vec3>& waypoints,
                                         const RobotParams& params, MotionStore& store);

/// Builds and checks the motion of `request` into `store`; `store.path` is the motion to fly.
/// @retval the error of the option or file named, or "motion rejected: <reason>" (a segment, a
///         drive, a time, a torque) when the robot cannot fly it
Result<void> build_motion(const MotionRequest& request, const RobotParams& params, MotionStore& store);

/// One line of what --time-scale auto did ("" when nothing was slowed).
std::string describe_scaling(const MotionStore& store);

/// The request's --torque-margin as a number (0.1 .. 1), for the controller's own check of the
/// motion it loads (ControllerConfig::torque_margin) as for the motion's.
/// @retval kInvalidArgument  not a number in range (named)
Result<double> parse_torque_margin(const MotionRequest& request);

}  // namespace robotenis::config
