// A FIFO with its storage inside it: room for N elements, of which the first
// `capacity` (1..N, chosen at construction) are used. push() and pop() never
// allocate; a full buffer refuses the push. No heap at all: it can live in
// static memory on a microcontroller.
#pragma once

#include <array>
#include <cstddef>

namespace robotenis::can {

template <typename T, std::size_t N>
class RingBuffer {
  static_assert(N > 0, "a ring buffer holds at least one element");

 public:
  /// `capacity` is clamped to 1..N.
  explicit RingBuffer(std::size_t capacity = N) : capacity_(clamp(capacity)) {}

  static constexpr std::size_t max_capacity() { return N; }
  std::size_t capacity() const { return capacity_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == capacity_; }

  /// Returns false (and leaves the buffer unchanged) when it is full.
  bool push(const T& value) {
    if (full()) {
      return false;
    }
    storage_[(head_ + size_) % capacity_] = value;
    ++size_;
    return true;
  }

  /// Returns false when the buffer is empty.
  bool pop(T& out) {
    if (empty()) {
      return false;
    }
    out = storage_[head_];
    head_ = (head_ + 1) % capacity_;
    --size_;
    return true;
  }

  /// The i-th oldest element, i < size().
  const T& at(std::size_t i) const { return storage_[(head_ + i) % capacity_]; }
  T& at(std::size_t i) { return storage_[(head_ + i) % capacity_]; }

  /// Removes the i-th oldest element, keeping the order of the others.
  void erase(std::size_t i) {
    for (std::size_t k = i; k + 1 < size_; ++k) {
      at(k) = at(k + 1);
    }
    --size_;
  }

  /// Empties the buffer and sets its capacity (clamped to 1..N).
  void reset(std::size_t capacity) {
    capacity_ = clamp(capacity);
    clear();
  }

  void clear() {
    head_ = 0;
    size_ = 0;
  }

 private:
  static constexpr std::size_t clamp(std::size_t capacity) { return capacity == 0 ? 1 : (capacity > N ? N : capacity); }

  std::array<T, N> storage_{};
  std::size_t capacity_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace robotenis::can
