// What a 1 kHz Linux process asks of the OS: locked memory, SCHED_FIFO, a CPU
// of its own, a periodic wake-up on absolute deadlines, and a clean stop on
// SIGINT/SIGTERM. Where the system refuses (no privileges, a container), the
// process goes on with a warning.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace robotenis::platform {

struct RealtimeRequest {
  int fifo_priority = 80;   // SCHED_FIFO priority, 1..99; 0 keeps the default scheduler
  int cpu = -1;             // pin to this CPU; -1 leaves the affinity alone
  bool lock_memory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE)
};

/// Applies what it can of `req`; returns one warning line per refusal.
std::vector<std::string> apply_realtime(const RealtimeRequest& req);

/// Installs SIGINT and SIGTERM handlers that set the stop flag.
void install_stop_signals();
/// True once SIGINT or SIGTERM arrived.
bool stop_requested();

/// Wakes up every period on absolute deadlines (clock_nanosleep with
/// TIMER_ABSTIME on CLOCK_MONOTONIC), so that the period does not drift with the
/// work done in it. A wake-up more than one period late counts as an overrun
/// and the schedule skips the missed periods instead of catching up in a burst.
class PeriodicTimer {
 public:
  explicit PeriodicTimer(std::uint64_t period_ns);
  /// Sleeps until the next deadline. @return the deadline's time [ns]
  std::uint64_t wait_next();
  std::uint64_t overruns() const { return overruns_; }
  std::uint64_t skipped_periods() const { return skipped_; }
  std::uint64_t max_lateness_ns() const { return max_late_ns_; }
  /// How late the last wake-up was after its deadline [ns] (0: on time).
  std::uint64_t last_lateness_ns() const { return last_late_ns_; }

 private:
  std::uint64_t period_ns_;
  std::uint64_t next_ns_;
  std::uint64_t overruns_ = 0;
  std::uint64_t skipped_ = 0;
  std::uint64_t max_late_ns_ = 0;
  std::uint64_t last_late_ns_ = 0;
};

}  // namespace robotenis::platform
