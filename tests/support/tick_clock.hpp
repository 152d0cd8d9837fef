// A clock the test sets by hand: the lock-step loops of the tests tick the
// controller themselves and tell it the time of each tick.
#pragma once

#include <cstdint>

#include "scheduler/clock.hpp"

namespace robotenis::test {

class TickClock final : public Clock {
 public:
  void set(std::uint64_t ns) { ns_ = ns; }

 private:
  std::uint64_t DoNowNs() const override { return ns_; }
  std::uint64_t ns_ = 0;
};

}  // namespace robotenis::test
