// A CAN bus for the harnesses: frames to receive are queued by the harness,
// frames sent are recorded, the error state is set by the harness. Fixed
// capacity; what does not fit is refused (kWouldBlock), as a full queue is.
#pragma once

#include <array>
#include <cstddef>

#include "drivers/can/can_bus.hpp"

namespace robotenis::fuzz {

class FakeBus final : public can::CanBus {
 public:
  static constexpr std::size_t kCapacity = 256;

  bool queue(const can::Frame& f) {
    if (rx_count_ - rx_pos_ >= kCapacity) return false;
    rx_[rx_count_++ % kCapacity] = f;
    return true;
  }
  /// Frames sent since the last clear_sent().
  std::size_t sent_count() const { return sent_count_; }
  const can::Frame& sent(std::size_t i) const { return sent_[i]; }
  void clear_sent() { sent_count_ = 0; }
  /// Frames taken by the receiver since the last clear_taken().
  std::size_t taken_count() const { return taken_count_; }
  const can::Frame& taken(std::size_t i) const { return taken_[i]; }
  void clear_taken() { taken_count_ = 0; }
  void set_error_state(can::ErrorState s) { state_ = s; }
  bool refuse_sends = false;

 private:
  Status DoSend(const can::Frame& f) override {
    if (state_ == can::ErrorState::kBusOff) return Status::kBusOff;
    if (refuse_sends || sent_count_ >= kCapacity) return Status::kWouldBlock;
    sent_[sent_count_++] = f;
    ++counters_.frames_sent;
    return Status::kOk;
  }
  Status DoReceive(can::Frame& out) override {
    if (rx_pos_ == rx_count_) return Status::kWouldBlock;
    out = rx_[rx_pos_++ % kCapacity];
    if (taken_count_ < kCapacity) taken_[taken_count_++] = out;
    ++counters_.frames_received;
    return Status::kOk;
  }
  can::ErrorState DoErrorState() const override { return state_; }
  const can::BusCounters& DoCounters() const override { return counters_; }

  std::array<can::Frame, kCapacity> rx_{};
  std::size_t rx_pos_ = 0;
  std::size_t rx_count_ = 0;
  std::array<can::Frame, kCapacity> sent_{};
  std::size_t sent_count_ = 0;
  std::array<can::Frame, kCapacity> taken_{};
  std::size_t taken_count_ = 0;
  can::ErrorState state_ = can::ErrorState::kErrorActive;
  can::BusCounters counters_{};
};

}  // namespace robotenis::fuzz
