// A fixed-capacity FIFO whose storage is allocated once, at construction.
// push() and pop() never allocate; a full buffer refuses the push.
#pragma once

#include <cstddef>
#include <memory>

namespace robotenis::can {

template <typename T>
class RingBuffer {
 public:
  explicit RingBuffer(std::size_t capacity)
      : storage_(new T[capacity > 0 ? capacity : 1]), capacity_(capacity) {}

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

  void clear() {
    head_ = 0;
    size_ = 0;
  }

 private:
  std::unique_ptr<T[]> storage_;
  std::size_t capacity_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace robotenis::can
