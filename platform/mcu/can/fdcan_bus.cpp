#include "can/fdcan_bus.hpp"

#include "can/fdcan_regs.hpp"
#include "common/mmio.hpp"

namespace robotenis::mcu {
namespace {

constexpr std::uint32_t kInitPolls = 100'000;
constexpr std::uint32_t kBytesPerWord = 4;
constexpr std::uint32_t kAllInterruptFlags = 0x3FFFFFFF;

/// The element is in the message RAM before it is requested (a no-op where
/// the host's tests build this file against memory of their own).
inline void element_written() {
#if defined(__arm__)
  data_sync_barrier();
#endif
}

}  // namespace

std::uint32_t FdcanBus::reg(std::uintptr_t offset) const { return read32(base_ + offset); }
void FdcanBus::set_reg(std::uintptr_t offset, std::uint32_t value) const { write32(base_ + offset, value); }
std::uintptr_t FdcanBus::ram_word_address(std::uint32_t word) const {
  return ram_base_ + std::uintptr_t{word} * kBytesPerWord;
}

// INIT is set or cleared in the CAN clock domain: wait until it reads back.
bool FdcanBus::set_init(bool init) const {
  const std::uint32_t cccr = reg(fdcan::kCccr);
  set_reg(fdcan::kCccr, init ? (cccr | fdcan::kCccrInit) : (cccr & ~(fdcan::kCccrInit | fdcan::kCccrCce)));
  for (std::uint32_t i = 0; i < kInitPolls; ++i) {
    if (((reg(fdcan::kCccr) & fdcan::kCccrInit) != 0) == init) {
      return true;
    }
  }
  return false;
}

Result<void> FdcanBus::open(const Config& config) {
  open_ = false;
  if (reg(fdcan::kEndn) != fdcan::kEndiannessValue) {
    return Error{Status::kUnavailable, 0, "FDCAN: no answer (its bus clock off?)", 0.0, 0.0};
  }
  ROBOTENIS_ASSIGN_OR_RETURN(
      timing_, fdcan::nominal_bit_timing(config.kernel_hz, config.bitrate_bps, config.sample_point_permille));
  const fdcan::RamSizes sizes{static_cast<std::uint32_t>(config.filter_count), config.rx_fifo_elements,
                              config.tx_fifo_elements};
  ROBOTENIS_ASSIGN_OR_RETURN(plan_, fdcan::plan_message_ram(sizes, ram_start_word_));
  if (!set_init(true)) {
    return Error{Status::kUnavailable, 0, "FDCAN: CCCR.INIT not set", 0.0, 0.0};
  }
  ROBOTENIS_TRY(write_configuration(config));
  recovery_ = fdcan::BusOffRecovery(config.bus_off_hold_off_us);
  if (!set_init(false)) {
    return Error{Status::kUnavailable, 0, "FDCAN: CCCR.INIT not cleared", 0.0, 0.0};
  }
  open_ = true;
  return {};
}

// With INIT set: CCE, classic CAN with automatic retransmission, the bit
// timing, the message RAM cleared and planned, the filters, reject the rest.
Result<void> FdcanBus::write_configuration(const Config& config) {
  set_reg(fdcan::kCccr, fdcan::kCccrInit | fdcan::kCccrCce);
  set_reg(fdcan::kNbtp, fdcan::nbtp_word(timing_));
  for (std::uint32_t w = plan_.filters_word; w < plan_.end_word; ++w) {
    write32(ram_word_address(w), 0);
  }
  for (std::size_t i = 0; i < config.filter_count; ++i) {
    ROBOTENIS_ASSIGN_OR_RETURN(const std::uint32_t s0, fdcan::standard_filter_element(config.filters[i]));
    write32(ram_word_address(plan_.filters_word + static_cast<std::uint32_t>(i)), s0);
  }
  set_reg(fdcan::kSidfc, plan_.sidfc);
  set_reg(fdcan::kXidfc, 0);
  set_reg(fdcan::kGfc, (fdcan::kGfcReject << fdcan::kGfcAnfsShift) | (fdcan::kGfcReject << fdcan::kGfcAnfeShift) |
                           fdcan::kGfcRrfs | fdcan::kGfcRrfe);
  set_reg(fdcan::kRxf0c, plan_.rxf0c);
  set_reg(fdcan::kRxf1c, 0);
  set_reg(fdcan::kRxbc, 0);
  set_reg(fdcan::kRxesc, plan_.rxesc);
  set_reg(fdcan::kTxbc, plan_.txbc);
  set_reg(fdcan::kTxesc, plan_.txesc);
  set_reg(fdcan::kTxefc, 0);
  set_reg(fdcan::kIe, 0);
  set_reg(fdcan::kIle, 0);
  set_reg(fdcan::kIr, kAllInterruptFlags);
  return {};
}

std::uint32_t FdcanBus::transmit_errors() const { return reg(fdcan::kEcr) & fdcan::kEcrTecMask; }
std::uint32_t FdcanBus::receive_errors() const {
  return (reg(fdcan::kEcr) >> fdcan::kEcrRecShift) & fdcan::kEcrRecMask;
}

can::ErrorState FdcanBus::DoErrorState() const {
  if (!open_) {
    return can::ErrorState::kBusOff;
  }
  return fdcan::error_state_from_psr(reg(fdcan::kPsr));
}

// Lost frames and protocol errors into the counters; the bus-off recovery.
void FdcanBus::service() {
  const std::uint32_t ir = reg(fdcan::kIr);
  if ((ir & fdcan::kIrRf0l) != 0) {
    ++counters_.rx_dropped;  // at least one: the flag says a frame was lost, not how many
  }
  if ((ir & fdcan::kIrPea) != 0) {
    ++counters_.error_frames;
  }
  set_reg(fdcan::kIr, ir & (fdcan::kIrRf0l | fdcan::kIrPea | fdcan::kIrBo | fdcan::kIrEp | fdcan::kIrMraf));
  const bool bus_off = (reg(fdcan::kPsr) & fdcan::kPsrBusOff) != 0;
  const bool init = (reg(fdcan::kCccr) & fdcan::kCccrInit) != 0;
  const std::uint64_t now_us = micros_ != nullptr ? micros_() : 0;
  if (recovery_.clear_init_now(bus_off, init, now_us)) {
    (void)set_init(false);  // the core now waits for 128 x 11 recessive bits
  }
}

Status FdcanBus::DoSend(const can::Frame& frame) {
  if (!open_ || (reg(fdcan::kPsr) & fdcan::kPsrBusOff) != 0) {
    return Status::kBusOff;
  }
  const Result<fdcan::Element> element = fdcan::encode_tx_element(frame);
  if (!element.ok()) {
    ++counters_.malformed;
    return Status::kInvalidArgument;
  }
  const std::uint32_t txfqs = reg(fdcan::kTxfqs);
  if ((txfqs & fdcan::kTxfqsFull) != 0) {
    ++counters_.tx_queue_full;
    return Status::kWouldBlock;
  }
  const std::uint32_t put = (txfqs >> fdcan::kTxfqsPutShift) & fdcan::kTxfqsPutMask;
  const std::uint32_t first = plan_.tx_fifo_word + put * static_cast<std::uint32_t>(fdcan::kElementWords);
  for (std::uint32_t i = 0; i < fdcan::kElementWords; ++i) {
    write32(ram_word_address(first + i), element.value()[i]);
  }
  element_written();
  set_reg(fdcan::kTxbar, 1U << put);
  ++counters_.frames_sent;
  return Status::kOk;
}

Status FdcanBus::DoReceive(can::Frame& out) {
  if (!open_) {
    return Status::kWouldBlock;
  }
  service();
  for (;;) {
    const std::uint32_t rxf0s = reg(fdcan::kRxf0s);
    if ((rxf0s & fdcan::kRxf0sFillMask) == 0) {
      return Status::kWouldBlock;
    }
    const std::uint32_t get = (rxf0s >> fdcan::kRxf0sGetShift) & fdcan::kIndexMask;
    const std::uint32_t first = plan_.rx_fifo0_word + get * static_cast<std::uint32_t>(fdcan::kElementWords);
    fdcan::Element words{};
    for (std::uint32_t i = 0; i < fdcan::kElementWords; ++i) {
      words[i] = read32(ram_word_address(first + i));
    }
    set_reg(fdcan::kRxf0a, get);  // the element is free again
    fdcan::RxInfo info;
    if (fdcan::decode_rx_element(words, out, info) != Status::kOk) {
      ++counters_.malformed;
      continue;
    }
    out.timestamp_us = micros_ != nullptr ? micros_() : 0;
    ++counters_.frames_received;
    return Status::kOk;
  }
}

}  // namespace robotenis::mcu
