#include "planning/target.hpp"

namespace robotenis {

const char* to_string(TargetVerdict v) {
  switch (v) {
    case TargetVerdict::kAccepted: return "accepted";
    case TargetVerdict::kRejected: return "rejected";
    case TargetVerdict::kSuperseded: return "superseded";
    case TargetVerdict::kMet: return "met";
  }
  return "unknown";
}

const char* to_string(TargetRejection r) {
  switch (r) {
    case TargetRejection::kNone: return "";
    case TargetRejection::kInvalid: return "a number that is not finite";
    case TargetRejection::kNotInFuture: return "arrival time not in the future";
    case TargetRejection::kTooSoon: return "arrival time closer than the minimum lead";
    case TargetRejection::kTooFar: return "arrival time beyond the planning horizon";
    case TargetRejection::kOutsideWorkspace: return "outside the workspace";
    case TargetRejection::kNoKinematics: return "no inverse kinematics or past a joint limit";
    case TargetRejection::kSpeedLimit: return "speed limit";
    case TargetRejection::kAccelLimit: return "acceleration limit";
    case TargetRejection::kDriveLimit: return "drive limit";
    case TargetRejection::kNotReady: return "not taking targets";
    case TargetRejection::kQueueFull: return "target queue full";
  }
  return "unknown";
}

}  // namespace robotenis
