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
constexpr char kSyncLine[] = {'t', '0', '8', '0', '0', slcan::kEndOfLine};  // SYNC: id 0x080, no data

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
  while ((read32(kUart + cmsdk_uart::kState) & cmsdk_uart::kStateRxFull) != 0) {
    const auto byte = static_cast<std::uint8_t>(read32(kUart + cmsdk_uart::kData));
    if (!rx_.push(byte)) {
      ++counters_.rx_dropped;
    }
    watch_for_sync(static_cast<char>(byte));
  }
}

// A line is the SYNC when it matches kSyncLine from its first byte to its CR.
void SlcanUartBus::watch_for_sync(char byte) {
  if (line_start_) {
    sync_match_ = 0;
  }
  line_start_ = byte == slcan::kEndOfLine;
  if (sync_match_ < sizeof kSyncLine && byte == kSyncLine[sync_match_]) {
    ++sync_match_;
  } else {
    sync_match_ = sizeof kSyncLine + 1;  // no SYNC in this line
  }
  if (sync_match_ == sizeof kSyncLine && sync_hook_ != nullptr) {
    sync_hook_();
  }
}

bool SlcanUartBus::queue_line(const char* line, std::size_t length) {
  if (tx_.room() < length) {
    return false;
  }
  for (std::size_t i = 0; i < length; ++i) {
    (void)tx_.push(static_cast<std::uint8_t>(line[i]));  // room checked above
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

Status SlcanUartBus::DoReceive(can::Frame& out) {
  std::uint8_t byte = 0;
  while (rx_.pop(byte)) {
    switch (decoder_.push(static_cast<char>(byte), out)) {
      case slcan::Event::kFrame:
        if (sync_hook_ != nullptr && out.id == canopen::kCobSync && !out.extended && out.dlc == 0) {
          ++syncs_received_;
          break;
        }
        out.timestamp_us = micros_ != nullptr ? micros_() : 0;
        ++counters_.frames_received;
        return Status::kOk;
      case slcan::Event::kOk: ++answers_ok_; break;
      case slcan::Event::kError: ++answers_error_; break;
      case slcan::Event::kTxDone: ++tx_done_; break;
      case slcan::Event::kMalformed: ++counters_.malformed; break;
      case slcan::Event::kNone: break;
    }
  }
  return Status::kWouldBlock;
}

}  // namespace robotenis::mcu
