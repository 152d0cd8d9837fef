#include "drive/drive_port.hpp"

namespace robotenis {

const char* to_string(DriveFault f) {
  switch (f) {
    case DriveFault::kNone: return "none";
    case DriveFault::kDriveFault: return "drive fault";
    case DriveFault::kHeartbeatLost: return "heartbeat lost";
    case DriveFault::kFeedbackLost: return "feedback lost";
    case DriveFault::kBusOff: return "bus off";
    case DriveFault::kConfiguration: return "configuration failed";
  }
  return "unknown";
}

}  // namespace robotenis
