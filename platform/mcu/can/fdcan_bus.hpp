// The CAN bus of the STM32H743: one FDCAN instance in classic CAN mode
// behind can::CanBus. The element words, the filters, the RAM plan and the
// bit timing come from fdcan_layout.* (tested on the host); this file only
// moves them to and from the registers and the message RAM.
//
// Polled, no interrupt: the tick's read task drains Rx FIFO 0 (32 elements,
// more than a period's traffic of three drives), send() writes the next Tx
// FIFO element (16) and requests it. Only the frames of the given filters
// are stored; everything else, and every remote frame, is rejected by the
// hardware. The error state is read from PSR; after a bus-off the core sits
// with CCCR.INIT set, and receive() clears it once the hold-off has passed
// (BusOffRecovery), after which the core counts 128 x 11 recessive bits and
// rejoins. Counters leave bits_sent at 0 (the CANopen master counts the load).
#pragma once

#include <cstddef>
#include <cstdint>

#include "can/fdcan_layout.hpp"
#include "can/fdcan_regs.hpp"
#include "core/status.hpp"
#include "drivers/can/can_bus.hpp"

namespace robotenis::mcu {

class FdcanBus final : public can::CanBus {
 public:
  using MicrosFn = std::uint64_t (*)();

  struct Config {
    std::uint32_t kernel_hz = 0;
    std::uint32_t bitrate_bps = 1'000'000;
    std::uint32_t sample_point_permille = 875;
    const can::Filter* filters = nullptr;  // standard filters only
    std::size_t filter_count = 0;
    std::uint32_t rx_fifo_elements = 32;
    std::uint32_t tx_fifo_elements = 16;
    std::uint64_t bus_off_hold_off_us = 100'000;
  };

  /// `base`: the instance's registers; `ram_start_word`: its share of the
  /// message RAM (FDCAN1 from word 0); `ram_base`: the message RAM (a
  /// host test gives memory of its own for both).
  FdcanBus(std::uintptr_t base, std::uint32_t ram_start_word, MicrosFn micros,
           std::uintptr_t ram_base = fdcan::kMessageRamBase)
      : base_(base), ram_base_(ram_base), ram_start_word_(ram_start_word), micros_(micros), recovery_(0) {}

  /// Configures the instance (its bus clock and pins on already) and joins the bus.
  /// @retval kUnavailable      the instance does not answer, or INIT does not follow
  /// @retval kInvalidArgument  a filter, size or the bit timing (what names it)
  Result<void> open(const Config& config);

  const fdcan::BitTiming& bit_timing() const { return timing_; }
  const fdcan::RamPlan& ram_plan() const { return plan_; }
  std::uint32_t bus_off_events() const { return recovery_.bus_off_events(); }
  std::uint32_t transmit_errors() const;  // TEC
  std::uint32_t receive_errors() const;   // REC

 private:
  Status DoSend(const can::Frame& frame) override;
  Status DoReceive(can::Frame& out) override;
  can::ErrorState DoErrorState() const override;
  const can::BusCounters& DoCounters() const override { return counters_; }

  std::uint32_t reg(std::uintptr_t offset) const;
  void set_reg(std::uintptr_t offset, std::uint32_t value) const;
  std::uintptr_t ram_word_address(std::uint32_t word) const;
  bool set_init(bool init) const;
  Result<void> write_configuration(const Config& config);
  void service();

  std::uintptr_t base_;
  std::uintptr_t ram_base_;
  std::uint32_t ram_start_word_;
  MicrosFn micros_;
  fdcan::BitTiming timing_{};
  fdcan::RamPlan plan_{};
  fdcan::BusOffRecovery recovery_;
  can::BusCounters counters_{};
  bool open_ = false;
};

}  // namespace robotenis::mcu
