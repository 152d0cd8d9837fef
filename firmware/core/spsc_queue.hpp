// A bounded single-producer / single-consumer queue without locks: one thread,
// interrupt or frame handler pushes, the control tick pops (or the other way
// round). Each side writes only its own index, with release/acquire ordering, so
// neither ever waits for the other; a full queue refuses the push and counts it.
// The indices are 32-bit atomics, lock-free on a Cortex-M7 and on a Linux host.
// Storage is inside the object: no heap.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace robotenis {

/// The largest capacity: the 32-bit free-running indices must tell full from empty.
inline constexpr std::size_t kSpscMaxCapacity = std::size_t{1} << 30U;

template <typename T, std::size_t N>
class SpscQueue {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");
  static_assert(N <= kSpscMaxCapacity, "capacity must fit the 32-bit indices");

 public:
  SpscQueue() = default;
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  /// Producer side. @return false (counted in refused()) when the queue is full.
  bool push(const T& value) {
    const std::uint32_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N) {
      refused_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    buf_[head & (N - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. @return false when the queue is empty.
  bool pop(T& out) {
    const std::uint32_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    out = buf_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Either side; a snapshot that may be stale by the time it is read.
  std::size_t size() const {
    return static_cast<std::size_t>(head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire));
  }
  bool empty() const { return size() == 0; }
  static constexpr std::size_t capacity() { return N; }
  /// Pushes refused because the queue was full.
  std::uint32_t refused() const { return refused_.load(std::memory_order_relaxed); }

 private:
  std::array<T, N> buf_{};
  std::atomic<std::uint32_t> head_{0};  // written by the producer only
  std::atomic<std::uint32_t> tail_{0};  // written by the consumer only
  std::atomic<std::uint32_t> refused_{0};
};

}  // namespace robotenis
