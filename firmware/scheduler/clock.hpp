// The one source of time for the control core. The scheduler and every task
// read time only through a Clock: on the board a real-time timer
// (platform/), on the host a SimulatedClock stepped in lock step with the
// plant, which makes every simulation deterministic and replayable.
#pragma once

#include <cstdint>

namespace robotenis {

/// A monotonic clock in nanoseconds since an arbitrary epoch.
class Clock {
 public:
  virtual ~Clock() = default;

  /// [ns] The current time. Must not go backwards; if it does, users clamp
  /// the negative durations to zero and count the event.
  std::uint64_t now_ns() const { return DoNowNs(); }

 private:
  virtual std::uint64_t DoNowNs() const = 0;
};

/// A clock that moves only when told to. Pure: no OS, no hardware.
class SimulatedClock final : public Clock {
 public:
  explicit SimulatedClock(std::uint64_t start_ns = 0) : now_ns_(start_ns) {}

  /// Moves the time forward by `dt_ns`.
  void advance_ns(std::uint64_t dt_ns) { now_ns_ += dt_ns; }

  /// Sets the time. Setting it backwards is allowed, to test the users'
  /// handling of a faulty clock.
  void set_ns(std::uint64_t t_ns) { now_ns_ = t_ns; }

 private:
  std::uint64_t DoNowNs() const override { return now_ns_; }

  std::uint64_t now_ns_;
};

}  // namespace robotenis
