// The latency self-test of a Linux board (robotenis-fw --latency-test): the
// firmware's 1 ms loop alone - the same PeriodicTimer, at the same priority and
// CPU - recording how late every wake-up is, in the shape of cyclictest's
// report (min, p50, p99, p99.9, max), with a verdict against the lateness the
// controller can absorb.
//
// The budget: a tick's frames (three RPDOs, then the SYNC) must be on the bus
// before the drives sample the next SYNC. The busiest measured bus cycle takes
// 84.6 % of the 1 ms period (README, "Drive bus"), which leaves ~150 us; the
// default budget is therefore 15 % of the period for the worst wake-up, and a
// tenth of that for p99.9 so that the worst case is rare rather than routine.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "platform/linux/realtime.hpp"

namespace robotenis::platform {

/// Wake-up lateness in 1 us bins up to kBins us, and one bin beyond.
class LatencyHistogram {
 public:
  static constexpr std::size_t kBins = 10000;  // 10 ms: ten periods late at 1 kHz

  void add(std::uint64_t late_ns);
  std::uint64_t samples() const { return samples_; }
  /// Exact extremes [us] (0 with no samples).
  double min_us() const;
  double max_us() const;
  /// The q-quantile (0 < q <= 1) by nearest rank, as the upper edge of its
  /// 1 us bin [us]: never below the true quantile, at most 1 us above it. A
  /// quantile in the overflow bin reads as the exact maximum.
  double quantile_us(double q) const;
  /// Samples in bin `us` (0..kBins; kBins is everything from kBins us on).
  std::uint64_t count(std::size_t us) const { return us <= kBins ? bins_[us] : 0; }

 private:
  std::array<std::uint64_t, kBins + 1> bins_{};
  std::uint64_t samples_ = 0;
  std::uint64_t min_ns_ = UINT64_MAX;
  std::uint64_t max_ns_ = 0;
};

struct LatencyBudget {
  double max_us = 150.0;  // the worst wake-up the loop absorbs at 1 ms (see above)
  double p999_us = 15.0;  // and what the 99.9th percentile must stay under
  /// The budget for `period_s`: 15 % and 1.5 % of the period.
  static LatencyBudget for_period(double period_s);
};

struct LatencyReport {
  double min_us = 0, p50_us = 0, p99_us = 0, p999_us = 0, max_us = 0;
  std::uint64_t samples = 0;
  std::uint64_t overruns = 0;  // wake-ups more than one period late
  LatencyBudget budget{};
  bool pass = false;
  std::string verdict;  // one line: pass/fail and which figure decided it
};

/// The report of `h` judged against `budget`.
LatencyReport judge(const LatencyHistogram& h, std::uint64_t overruns, const LatencyBudget& budget);

struct LatencyTestOptions {
  double seconds = 10.0;
  std::uint64_t period_ns = 1000000;
  RealtimeRequest realtime{};
  LatencyBudget budget{};
};

/// Runs the loop for `seconds` (or until SIGINT/SIGTERM, when the stop
/// signals are installed). `warnings` gets one line per real-time setting the
/// system refused. The histogram is allocated before the loop; nothing in it is.
/// @retval kInvalidArgument  seconds not in (0, 86400] or a zero period
Result<LatencyReport> run_latency_test(const LatencyTestOptions& options, std::vector<std::string>& warnings,
                                       LatencyHistogram* histogram_out = nullptr);

/// The report as the text block robotenis-fw prints.
std::string format_report(const LatencyReport& r);

}  // namespace robotenis::platform
