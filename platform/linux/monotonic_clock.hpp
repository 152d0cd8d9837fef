// The host's and the board's monotonic clock (CLOCK_MONOTONIC) as the
// scheduler's Clock.
#pragma once

#include <cstdint>

#include "scheduler/clock.hpp"

namespace robotenis::platform {

class MonotonicClock final : public Clock {
 private:
  std::uint64_t DoNowNs() const override;
};

/// CLOCK_MONOTONIC now, in ns.
std::uint64_t monotonic_now_ns();

}  // namespace robotenis::platform
