// Duration statistics of a periodic activity (a task's execution time, the
// interval between ticks): PX4's perf counter without its registry or heap.
// Plain data, integer nanoseconds, so it can be copied into telemetry as is.
#pragma once

#include <cstdint>

namespace robotenis {

struct PerfCounter {
  std::uint64_t count = 0;    // samples recorded
  std::uint64_t last_ns = 0;  // the latest sample
  std::uint64_t min_ns = 0;   // 0 while count == 0
  std::uint64_t max_ns = 0;
  std::uint64_t sum_ns = 0;  // running sum; wraps only after 584 years of samples

  void record(std::uint64_t ns) {
    if (count == 0 || ns < min_ns) {
      min_ns = ns;
    }
    if (ns > max_ns) {
      max_ns = ns;
    }
    last_ns = ns;
    sum_ns += ns;
    ++count;
  }

  /// [ns] Mean of the samples (rounded down), 0 when there are none.
  std::uint64_t mean_ns() const { return count == 0 ? 0 : sum_ns / count; }

  void reset() { *this = PerfCounter{}; }
};

}  // namespace robotenis
