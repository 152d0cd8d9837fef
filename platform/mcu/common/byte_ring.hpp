// A single-producer, single-consumer ring of bytes in static storage: an
// interrupt handler pushes, the main loop (or a lower-priority handler) pops.
// On a single core the two indices, each written by one side only, need no
// lock: each side publishes its index after its data (volatile, a compiler
// barrier between).
#pragma once

#include <cstddef>
#include <cstdint>

namespace robotenis::mcu {

template <std::size_t N>
class ByteRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");

 public:
  /// Producer side. @return false (the byte is lost) when full.
  bool push(std::uint8_t byte) {
    const std::uint32_t head = head_;
    if (head - tail_ >= N) {
      return false;
    }
    buf_[head & (N - 1)] = byte;
    __asm__ volatile("" ::: "memory");
    head_ = head + 1;
    return true;
  }

  /// Producer side: all of `bytes[0..n)`, published at once. @return false (nothing is pushed)
  /// when there is no room for all of them.
  bool push(const std::uint8_t* bytes, std::size_t n) {
    const std::uint32_t head = head_;
    if (N - (head - tail_) < n) {
      return false;
    }
    for (std::size_t i = 0; i < n; ++i) {
      buf_[(head + i) & (N - 1)] = bytes[i];
    }
    __asm__ volatile("" ::: "memory");
    head_ = head + static_cast<std::uint32_t>(n);
    return true;
  }

  /// Consumer side. @return false when empty.
  bool pop(std::uint8_t& out) {
    const std::uint32_t tail = tail_;
    if (head_ == tail) {
      return false;
    }
    out = buf_[tail & (N - 1)];
    __asm__ volatile("" ::: "memory");
    tail_ = tail + 1;
    return true;
  }

  bool empty() const { return head_ == tail_; }
  /// Bytes free for the producer (at least this many, as the consumer may be popping).
  std::size_t room() const { return N - (head_ - tail_); }

 private:
  std::uint8_t buf_[N] = {};
  volatile std::uint32_t head_ = 0;
  volatile std::uint32_t tail_ = 0;
};

}  // namespace robotenis::mcu
