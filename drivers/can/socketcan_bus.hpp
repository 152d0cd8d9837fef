// The SocketCAN backend of CanBus: a raw CAN socket on a Linux interface
// (can0, vcan0, ...), non-blocking. socketcan_bus.cpp is the only file of the
// project that includes <linux/can.h>; this header includes no OS header.
//
//   const SocketCanBus::Filter tpdo[] = {{0x180, 0x780, false}};  // 0x180..0x1FF
//   Result<std::unique_ptr<SocketCanBus>> bus = SocketCanBus::open("can0", tpdo, 1);
//   if (!bus.ok()) {
//     // bus.error().context: "CAN interface 'can0': not found (No such device)"
//   }
//
// Received frames carry the kernel's receive time, on CLOCK_MONOTONIC (the
// clock the control loop sleeps on), in microseconds. Error frames are
// enabled: the controller's bus-off, error-passive and restart reports update
// error_state() and count in error_frames; they are never returned as frames.
//
// Bus-off recovery: the CAN controller is restarted after the bus-off recovery
// time, and its restart report (CAN_ERR_RESTARTED) brings error_state() back to
// error-active, so that the master resumes. Either the kernel does it (the
// interface's restart-ms, `ip link set can0 type can restart-ms 100`), or, with
// Options::bus_off_restart_us, this bus asks the kernel for the restart itself
// (rtnetlink, IFLA_CAN_RESTART: needs CAP_NET_ADMIN) that long after the
// bus-off report, and again every bus_off_restart_us while still off.
// A refused request is counted (SocketCanStats::restart_failures, last_restart_errno).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "drivers/can/can_bus.hpp"

namespace robotenis::can {

/// Counters of the SocketCAN backend beyond BusCounters.
struct SocketCanStats {
  std::uint64_t timestamps_missing = 0;  // frames without a kernel time stamp (stamped on reading)
  std::uint32_t last_error_class = 0;    // CAN_ERR_* class bits of the last error frame
  std::uint8_t tx_error_counter = 0;     // as last reported by the controller
  std::uint8_t rx_error_counter = 0;
  std::uint64_t bus_offs = 0;          // bus-off reports
  std::uint64_t restarts = 0;          // restart reports (CAN_ERR_RESTARTED)
  std::uint64_t restart_requests = 0;  // explicit restarts asked (Options::bus_off_restart_us)
  std::uint64_t restart_failures = 0;  // of them, refused by the kernel
  int last_restart_errno = 0;          // why the last one was refused
};

class SocketCanBus final : public CanBus {
 public:
  /// Accepts frames with (id & mask) == (this->id & mask) of the given format.
  using Filter = can::Filter;
  static constexpr std::size_t kMaxFilters = 32;
  /// Longest interface name Linux takes (IFNAMSIZ - 1).
  static constexpr std::size_t kMaxNameLength = 15;

  struct Options {
    const Filter* filters = nullptr;  // none: every frame
    std::size_t n_filters = 0;
    int receive_buffer_bytes = 0;  // SO_RCVBUF; 0: the kernel's default
    /// After a bus-off report, ask the kernel to restart the controller this
    /// long after it (then again every as long while off). 0: leave it to the
    /// interface's restart-ms. [µs]
    std::uint64_t bus_off_restart_us = 0;
  };

  /// Opens a raw CAN socket on `iface`, non-blocking, with the receive filters,
  /// error frames, kernel time stamps and drop counting enabled.
  /// On failure the error's context is one line that names the interface, the
  /// failed step and the system's reason, e.g.
  /// "CAN interface 'vcan9': not found (No such device)".
  /// @retval kOk               the value holds the open bus
  /// @retval kInvalidArgument  empty or too long name, more than kMaxFilters
  ///                           filters, or an id/mask beyond 11 (29) bits
  /// @retval kUnavailable      no such interface, not a CAN interface, or down
  /// @retval kIoError          the OS refused the socket, an option or bind
  static Result<std::unique_ptr<SocketCanBus>> open(const char* iface, const Options& options);
  static Result<std::unique_ptr<SocketCanBus>> open(const char* iface, const Filter* filters = nullptr,
                                                    std::size_t n_filters = 0);
  template <std::size_t N>
  static Result<std::unique_ptr<SocketCanBus>> open(const char* iface, const std::array<Filter, N>& filters) {
    return open(iface, filters.data(), N);
  }

  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  /// The socket, for poll()/select() by a caller that waits on several.
  int fd() const { return fd_; }
  const char* interface_name() const { return iface_; }
  const SocketCanStats& stats() const { return stats_; }

  /// Waits until a frame (or error report) can be read, at most `timeout_us`.
  /// @retval kOk        something can be read
  /// @retval kTimeout   nothing arrived in time (or a signal interrupted the wait)
  /// @retval kIoError   poll() failed
  Status wait_readable(std::int64_t timeout_us);

 private:
  SocketCanBus(int fd, const char* iface);

  /// @retval kOk / kInvalidArgument / kBusOff / kWouldBlock (ENOBUFS, EAGAIN) / kIoError
  Status DoSend(const Frame& frame) override;
  /// Skips (and counts) error frames and malformed frames, at most a bounded
  /// number per call.
  /// @retval kOk / kWouldBlock / kIoError
  Status DoReceive(Frame& out) override;
  ErrorState DoErrorState() const override { return state_; }
  const BusCounters& DoCounters() const override { return counters_; }

  void on_error_frame(std::uint32_t can_id, const std::uint8_t* data);
  /// The explicit restart, when it is due (Options::bus_off_restart_us).
  void restart_if_due();

  int fd_ = -1;
  unsigned int ifindex_ = 0;
  std::uint64_t restart_us_ = 0;
  std::uint64_t next_restart_at_us_ = 0;  // monotonic [µs], while bus-off
  char iface_[kMaxNameLength + 1]{};
  ErrorState state_ = ErrorState::kErrorActive;
  BusCounters counters_;
  SocketCanStats stats_;
};

}  // namespace robotenis::can
