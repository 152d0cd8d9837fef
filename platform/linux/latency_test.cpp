#include "platform/linux/latency_test.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

namespace robotenis::platform {
namespace {

constexpr double kNsPerUs = 1000.0;
constexpr double kMaxSeconds = 86400.0;
constexpr double kMaxShare = 0.15;    // of the period, for the worst wake-up
constexpr double kP999Share = 0.015;  // of the period, for the 99.9th percentile

}  // namespace

void LatencyHistogram::add(std::uint64_t late_ns) {
  const std::uint64_t us = late_ns / 1000U;
  ++bins_[us < kBins ? us : kBins];
  ++samples_;
  min_ns_ = std::min(min_ns_, late_ns);
  max_ns_ = std::max(max_ns_, late_ns);
}

double LatencyHistogram::min_us() const { return samples_ == 0 ? 0.0 : static_cast<double>(min_ns_) / kNsPerUs; }
double LatencyHistogram::max_us() const { return samples_ == 0 ? 0.0 : static_cast<double>(max_ns_) / kNsPerUs; }

double LatencyHistogram::quantile_us(double q) const {
  if (samples_ == 0) return 0.0;
  // Nearest rank: the smallest sample with at least ceil(q n) samples at or below it.
  const double want = std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(samples_));
  const auto rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(want));
  std::uint64_t seen = 0;
  for (std::size_t us = 0; us < kBins; ++us) {
    seen += bins_[us];
    if (seen >= rank) return std::min(static_cast<double>(us + 1), max_us());
  }
  return max_us();
}

LatencyBudget LatencyBudget::for_period(double period_s) {
  LatencyBudget b;
  b.max_us = kMaxShare * period_s * 1e6;
  b.p999_us = kP999Share * period_s * 1e6;
  return b;
}

LatencyReport judge(const LatencyHistogram& h, std::uint64_t overruns, const LatencyBudget& budget) {
  LatencyReport r;
  r.samples = h.samples();
  r.min_us = h.min_us();
  r.p50_us = h.quantile_us(0.5);
  r.p99_us = h.quantile_us(0.99);
  r.p999_us = h.quantile_us(0.999);
  r.max_us = h.max_us();
  r.overruns = overruns;
  r.budget = budget;
  char line[160];
  if (r.samples == 0) {
    r.pass = false;
    (void)std::snprintf(line, sizeof line, "FAIL: no wake-up was measured");
  } else if (r.max_us > budget.max_us) {
    r.pass = false;
    (void)std::snprintf(line, sizeof line, "FAIL: worst wake-up %.1f us late, above the budget of %.1f us", r.max_us,
                        budget.max_us);
  } else if (r.p999_us > budget.p999_us) {
    r.pass = false;
    (void)std::snprintf(line, sizeof line, "FAIL: p99.9 %.1f us, above the budget of %.1f us", r.p999_us,
                        budget.p999_us);
  } else {
    r.pass = true;
    (void)std::snprintf(line, sizeof line, "PASS: worst %.1f us <= %.1f us, p99.9 %.1f us <= %.1f us", r.max_us,
                        budget.max_us, r.p999_us, budget.p999_us);
  }
  r.verdict = line;
  return r;
}

Result<LatencyReport> run_latency_test(const LatencyTestOptions& o, std::vector<std::string>& warnings,
                                       LatencyHistogram* histogram_out) {
  if (!(o.seconds > 0.0) || o.seconds > kMaxSeconds) {
    return make_error(Status::kInvalidArgument, "--latency-test: %g s is not in (0, 86400]", o.seconds);
  }
  if (o.period_ns == 0) return make_error(Status::kInvalidArgument, "latency test: the period must be > 0");
  auto h = std::make_unique<LatencyHistogram>();  // 80 kB: off the stack, before the loop
  warnings = apply_realtime(o.realtime);
  const auto n = static_cast<std::uint64_t>(o.seconds * 1e9 / static_cast<double>(o.period_ns));
  PeriodicTimer timer(o.period_ns);
  for (std::uint64_t i = 0; i < n && !stop_requested(); ++i) {
    timer.wait_next();
    h->add(timer.last_lateness_ns());
  }
  LatencyReport r = judge(*h, timer.overruns(), o.budget);
  if (histogram_out != nullptr) *histogram_out = *h;
  return r;
}

std::string format_report(const LatencyReport& r) {
  char text[512];
  (void)std::snprintf(text, sizeof text,
                      "wake-up lateness over %llu periods [us]:\n"
                      "  min %8.1f   p50 %8.1f   p99 %8.1f   p99.9 %8.1f   max %8.1f\n"
                      "  overruns (more than one period late): %llu\n"
                      "  %s\n",
                      static_cast<unsigned long long>(r.samples), r.min_us, r.p50_us, r.p99_us, r.p999_us, r.max_us,
                      static_cast<unsigned long long>(r.overruns), r.verdict.c_str());
  return text;
}

}  // namespace robotenis::platform
