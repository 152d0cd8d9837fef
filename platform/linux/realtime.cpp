#include "platform/linux/realtime.hpp"

#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <time.h>

#include <cstring>

#include "platform/linux/monotonic_clock.hpp"

namespace robotenis::platform {
namespace {

volatile sig_atomic_t g_stop = 0;

void on_signal(int) { g_stop = 1; }

std::string refused(const char* what) {
  return std::string(what) + ": " + std::strerror(errno) + " (continuing without it)";
}

}  // namespace

std::vector<std::string> apply_realtime(const RealtimeRequest& req) {
  std::vector<std::string> warnings;
  if (req.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) warnings.push_back(refused("mlockall"));
  if (req.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(req.cpu), &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) warnings.push_back(refused("CPU affinity"));
  }
  if (req.fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = req.fifo_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) warnings.push_back(refused("SCHED_FIFO"));
  }
  return warnings;
}

void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() { return g_stop != 0; }

PeriodicTimer::PeriodicTimer(std::uint64_t period_ns) : period_ns_(period_ns), next_ns_(monotonic_now_ns()) {}

std::uint64_t PeriodicTimer::wait_next() {
  next_ns_ += period_ns_;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(next_ns_ / 1000000000ULL);
  ts.tv_nsec = static_cast<long>(next_ns_ % 1000000000ULL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    if (g_stop) break;
  }
  const std::uint64_t now = monotonic_now_ns();
  last_late_ns_ = 0;
  if (now > next_ns_) {
    const std::uint64_t late = now - next_ns_;
    last_late_ns_ = late;
    if (late > max_late_ns_) max_late_ns_ = late;
    if (late > period_ns_) {
      ++overruns_;
      const std::uint64_t missed = late / period_ns_;
      skipped_ += missed;
      next_ns_ += missed * period_ns_;
    }
  }
  return next_ns_;
}

}  // namespace robotenis::platform
