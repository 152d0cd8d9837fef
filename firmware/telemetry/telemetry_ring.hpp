// A fixed-capacity ring of telemetry records, written once a tick by the
// telemetry task and drained by whoever consumes it (the simulation's log, the
// firmware process's report). Single producer, single consumer; on the same
// thread in the lock-step simulation. When the consumer falls behind, the
// newest record is dropped and counted: the tick never waits.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace robotenis {

template <typename T, std::size_t N>
class TelemetryRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");

 public:
  /// @return false (and counts a drop) when the ring is full.
  bool push(const T& record) {
    if (head_ - tail_ >= N) {
      ++dropped_;
      return false;
    }
    buf_[head_ & (N - 1)] = record;
    ++head_;
    return true;
  }
  /// @return false when the ring is empty.
  bool pop(T& out) {
    if (tail_ == head_) return false;
    out = buf_[tail_ & (N - 1)];
    ++tail_;
    return true;
  }
  std::size_t size() const { return static_cast<std::size_t>(head_ - tail_); }
  static constexpr std::size_t capacity() { return N; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  std::array<T, N> buf_{};
  std::uint64_t head_ = 0;
  std::uint64_t tail_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace robotenis
