#include "board/mps2-an500/slcan_uart_bus.hpp"

#include "board/mps2-an500/cmsdk_uart_regs.hpp"
#include "board/mps2-an500/mps2_an500_map.hpp"
#include "common/armv7m_regs.hpp"
#include "common/mmio.hpp"
#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/codec.hpp"

namespace robotenis::mcu {
namespace {

constexpr Address kUart = mps2_an500::kUart1Base;

}  // namespace

Result<void> SlcanUartBus::open(std::uint32_t bitrate_bps) {
  char command[slcan::kMaxLine];
  const std::size_t n = slcan::encode_bitrate(bitrate_bps, command, sizeof command);
  if (n == 0) {
    return Error{Status::kInvalidArgument, 0, "SLCAN bit rate", static_cast<double>(bitrate_bps), 0.0};
  }
  write32(kUart + cmsdk_uart::kBaudDiv, cmsdk_uart::kMinBaudDiv);
  write32(kUart + cmsdk_uart::kIntStatus, cmsdk_uart::kIntRx | cmsdk_uart::kIntTx | cmsdk_uart::kIntRxOverrun);
  write32(kUart + cmsdk_uart::kCtrl, cmsdk_uart::kCtrlTxEnable | cmsdk_uart::kCtrlRxEnable |
                                         cmsdk_uart::kCtrlRxInterrupt | cmsdk_uart::kCtrlTxInterrupt);
  // Receive at the highest priority (a byte waits in a one-byte buffer); transmit at the
  // lowest, below the tick: the frames a tick queues go out after it.
  armv7m::nvic_set_priority(mps2_an500::kIrqUart1Tx, armv7m::kLowestPriority);
  armv7m::nvic_enable(mps2_an500::kIrqUart1Rx);
  armv7m::nvic_enable(mps2_an500::kIrqUart1Tx);
  constexpr char kOpen[] = {'O', slcan::kEndOfLine};
  if (!queue_line(command, n) || !queue_line(kOpen, sizeof kOpen)) {
    return Error{Status::kWouldBlock, 0, "SLCAN transmit ring"};
  }
  return {};
}

void SlcanUartBus::on_receive_interrupt() {
  write32(kUart + cmsdk_uart::kIntStatus, cmsdk_uart::kIntRx);
  can::Frame frame;
  while ((read32(kUart + cmsdk_uart::kState) & cmsdk_uart::kStateRxFull) != 0) {
    const auto byte = static_cast<char>(read32(kUart + cmsdk_uart::kData));
    const slcan::Event event = decoder_.push(byte, frame);
    if (event != slcan::Event::kNone) {
      on_line(event, frame);
    }
  }
}

void SlcanUartBus::on_line(slcan::Event event, can::Frame& frame) {
  switch (event) {
    case slcan::Event::kFrame:
      if (sync_hook_ != nullptr && frame.id == canopen::kCobSync && !frame.extended && frame.dlc == 0) {
        ++syncs_received_;
        sync_hook_();
        return;
      }
      frame.timestamp_us = micros_ != nullptr ? micros_() : 0;
      if (rx_.push(frame)) {
        ++counters_.frames_received;
      } else {
        ++counters_.rx_dropped;
      }
      return;
    case slcan::Event::kOk: ++answers_ok_; return;
    case slcan::Event::kError: ++answers_error_; return;
    case slcan::Event::kTxDone: ++tx_done_; return;
    case slcan::Event::kMalformed: ++counters_.malformed; return;
    case slcan::Event::kNone: return;
  }
}

bool SlcanUartBus::queue_line(const char* line, std::size_t length) {
  if (!tx_.push(reinterpret_cast<const std::uint8_t*>(line), length)) {
    return false;
  }
  start_transmit();
  return true;
}

// The first byte of a burst is written here; the transmit interrupt sends
// the others. tx_busy_ is shared with that interrupt: checked and set with
// the interrupts masked.
void SlcanUartBus::start_transmit() {
  const CriticalSection masked;
  std::uint8_t byte = 0;
  if (!tx_busy_ && tx_.pop(byte)) {
    tx_busy_ = true;
    write32(kUart + cmsdk_uart::kData, byte);
  }
}

void SlcanUartBus::on_transmit_interrupt() {
  write32(kUart + cmsdk_uart::kIntStatus, cmsdk_uart::kIntTx);
  std::uint8_t byte = 0;
  if (tx_.pop(byte)) {
    write32(kUart + cmsdk_uart::kData, byte);
  } else {
    tx_busy_ = false;
  }
}

Status SlcanUartBus::DoSend(const can::Frame& frame) {
  char line[slcan::kMaxLine];
  const std::size_t n = slcan::encode(frame, line, sizeof line);
  if (n == 0) {
    ++counters_.malformed;
    return Status::kInvalidArgument;
  }
  if (!queue_line(line, n)) {
    ++counters_.tx_queue_full;
    return Status::kWouldBlock;
  }
  ++counters_.frames_sent;
  // bits_sent stays 0 here: the master already counts the bus load (the stuffed
  // bits of each frame), and counting it twice would cost the tick again.
  return Status::kOk;
}

Status SlcanUartBus::DoReceive(can::Frame& out) { return rx_.pop(out) ? Status::kOk : Status::kWouldBlock; }

}  // namespace robotenis::mcu
