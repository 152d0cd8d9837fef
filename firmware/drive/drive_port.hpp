// The control core's one port to its three drives. The in-process simulated
// drives (host_sim/) and the CANopen CiA 402 master (drivers/canopen/) both
// implement it, so the core does not know which bus, if any, is behind it.
//
// Timing contract, the same as a fieldbus with a SYNC at every tick:
//   tick k: read() returns the feedback sampled at the start of tick k;
//           write() hands over the command, which the drives apply from
//           tick k+1 on (one tick of transport delay).
// The command is level-triggered: `enable` says, every tick, whether the
// drives should be in Operation Enabled; the port walks its drives' power
// state machines towards that state and reports progress in the feedback.
#pragma once

#include <array>
#include <cstdint>

#include "core/status.hpp"
#include "params/robot_params.hpp"

namespace robotenis {

/// Why an axis is not usable. kNone means healthy.
enum class DriveFault : std::uint8_t {
  kNone = 0,
  kDriveFault,     // the drive reports a fault (statusword fault bit or an EMCY)
  kHeartbeatLost,  // its heartbeat stopped
  kFeedbackLost,   // its cyclic feedback is missing for more than the allowed cycles
  kBusOff,         // the bus went off; nothing reaches the drive
  kConfiguration,  // start-up configuration (SDO) failed
};

const char* to_string(DriveFault f);

struct AxisFeedback {
  double position_rad = 0.0;  // joint side, after the gear
  bool fresh = false;         // a sample arrived for this tick
  bool enabled = false;       // the drive is in Operation Enabled
  DriveFault fault = DriveFault::kNone;
  std::uint16_t error_code = 0;  // CiA 301 / 402 error code, when the drive sent one
};

struct DriveFeedback {
  std::array<AxisFeedback, kNumArms> axis{};
};

struct DriveCommand {
  std::array<double, kNumArms> velocity_rad_s{};  // joint side
  bool enable = false;
  /// Level-triggered like `enable`, and only with enable false: while set, the
  /// port acknowledges the faults it has latched (a fault that still holds is
  /// reported again by the next read) and asks every drive in Fault to clear it
  /// (CiA 402: controlword bit 7, on its rising edge).
  bool fault_reset = false;
};

class DrivePort {
 public:
  virtual ~DrivePort() = default;

  /// First step of every tick: the feedback that arrived for this tick.
  /// @retval kOk          `out` holds this tick's feedback (check `fresh` per axis)
  /// @retval kBusOff      the bus is off; `out` says which axes are affected
  Status read(std::uint64_t now_us, DriveFeedback& out) { return DoRead(now_us, out); }

  /// Last control step of every tick: the command, applied from the next tick.
  /// @retval kOk               sent
  /// @retval kInvalidArgument  a velocity is not finite (nothing is sent)
  /// @retval kWouldBlock       the transport could not take it this tick (counted)
  /// @retval kBusOff           the bus is off
  Status write(std::uint64_t now_us, const DriveCommand& cmd) { return DoWrite(now_us, cmd); }

 private:
  virtual Status DoRead(std::uint64_t now_us, DriveFeedback& out) = 0;
  virtual Status DoWrite(std::uint64_t now_us, const DriveCommand& cmd) = 0;
};

}  // namespace robotenis
