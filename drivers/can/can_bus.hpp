// One small CAN bus interface: non-blocking send and receive, the controller's
// error state, counters. Backends: SocketCAN (socketcan_bus.*, the only file
// that includes <linux/can.h>) and an in-process bus (memory_bus.*).
#pragma once

#include "core/status.hpp"
#include "drivers/can/can_frame.hpp"

namespace robotenis::can {

class CanBus {
 public:
  virtual ~CanBus() = default;

  /// Queues a frame for transmission without blocking.
  /// @retval kOk               queued
  /// @retval kInvalidArgument  dlc > 8 or id out of range (counted as malformed, not sent)
  /// @retval kWouldBlock       no room in the transmit queue (counted in tx_queue_full)
  /// @retval kBusOff           the controller is bus-off
  /// @retval kIoError          the OS refused the frame
  Status send(const Frame& frame) { return DoSend(frame); }

  /// Takes the oldest received frame without blocking.
  /// @retval kOk          `out` holds a frame with its receive timestamp
  /// @retval kWouldBlock  nothing received
  /// @retval kIoError     the OS reported an error
  Status receive(Frame& out) { return DoReceive(out); }

  ErrorState error_state() const { return DoErrorState(); }
  const BusCounters& counters() const { return DoCounters(); }

 private:
  virtual Status DoSend(const Frame& frame) = 0;
  virtual Status DoReceive(Frame& out) = 0;
  virtual ErrorState DoErrorState() const = 0;
  virtual const BusCounters& DoCounters() const = 0;
};

}  // namespace robotenis::can
