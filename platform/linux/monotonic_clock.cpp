#include "platform/linux/monotonic_clock.hpp"

#include <time.h>

namespace robotenis::platform {

std::uint64_t monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

std::uint64_t MonotonicClock::DoNowNs() const { return monotonic_now_ns(); }

}  // namespace robotenis::platform
