// The CAN bus of the QEMU board: SLCAN text over UART1 (can/slcan.hpp), to
// a host peer on QEMU's `-serial` (the plant and its simulated drives) or, on
// a bench, to a USB-serial CAN adapter. UART1's receive interrupt decodes the
// bytes as they arrive and puts each whole frame, stamped with its arrival
// time, into a ring of frames: the link behaves like a CAN controller's
// receive FIFO, and receive() only takes a frame from it (decoding in the
// tick instead cost it ~1 000 instructions a frame). The CPU sleeps in WFI
// between interrupts, never polls.
//
// The counters leave bits_sent at 0 (the CANopen master counts the bus load
// itself; counting stuffed bits twice would cost the tick again).
//
// send() puts the line into a transmit ring and returns; UART1's transmit
// interrupt (its one-byte buffer emptied) feeds the next byte, so a frame
// (~22 bytes, ~150 us at 1.5 Mbaud) never holds up the tick. That interrupt
// has the lowest priority, below the tick's: the bytes of a tick's frames
// go out after the tick (where the link's cost is counted apart from it).
#pragma once

#include <cstdint>

#include "can/slcan.hpp"
#include "common/byte_ring.hpp"
#include "core/spsc_queue.hpp"
#include "core/status.hpp"
#include "drivers/can/can_bus.hpp"

namespace robotenis::mcu {

class SlcanUartBus final : public can::CanBus {
 public:
  /// The time stamps of received frames, in microseconds.
  using MicrosFn = std::uint64_t (*)();
  explicit SlcanUartBus(MicrosFn micros) : micros_(micros) {}

  /// Sets up UART1 and its receive interrupt, then asks the adapter for
  /// `bitrate_bps` and opens the channel (Sn, O).
  /// @retval kInvalidArgument  the bit rate is not one of SLCAN's
  Result<void> open(std::uint32_t bitrate_bps);

  /// UART1's receive interrupt: decodes the received bytes; a whole frame goes into the ring.
  void on_receive_interrupt();
  /// UART1's transmit interrupt: the next byte of the transmit ring, if any.
  void on_transmit_interrupt();

  /// The processor-in-the-loop pacing: `hook` is called from the receive
  /// interrupt each time a SYNC (id 0x080, no data) has arrived, and the
  /// link keeps those SYNCs to itself (a SYNC producer never expects one).
  /// Every frame received before the SYNC is in the ring by then.
  using SyncHook = void (*)();
  void set_sync_hook(SyncHook hook) { sync_hook_ = hook; }
  std::uint64_t syncs_received() const { return syncs_received_; }

  std::uint64_t answers_ok() const { return answers_ok_; }
  std::uint64_t answers_error() const { return answers_error_; }
  std::uint64_t tx_done() const { return tx_done_; }

 private:
  Status DoSend(const can::Frame& frame) override;
  Status DoReceive(can::Frame& out) override;
  can::ErrorState DoErrorState() const override { return can::ErrorState::kErrorActive; }
  const can::BusCounters& DoCounters() const override { return counters_; }

  /// Queues a line; false (nothing queued) when the ring has no room for it.
  bool queue_line(const char* line, std::size_t length);
  void start_transmit();
  /// A line the receive interrupt completed.
  void on_line(slcan::Event event, can::Frame& frame);

  static constexpr std::size_t kRxRingFrames = 64;  // more than a period's traffic, or the bring-up's SDO burst
  static constexpr std::size_t kTxRingBytes = 1024;
  MicrosFn micros_;
  SpscQueue<can::Frame, kRxRingFrames> rx_;  // the receive interrupt pushes, receive() pops
  ByteRing<kTxRingBytes> tx_;
  volatile bool tx_busy_ = false;  // a byte is in the UART; its interrupt will send the next
  slcan::Decoder decoder_;
  can::BusCounters counters_{};
  std::uint64_t answers_ok_ = 0;
  std::uint64_t answers_error_ = 0;
  std::uint64_t tx_done_ = 0;
  SyncHook sync_hook_ = nullptr;
  std::uint64_t syncs_received_ = 0;
};

}  // namespace robotenis::mcu
