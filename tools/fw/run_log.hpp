// robotenis-fw --log FILE: every tick's telemetry as CSV, in the columns of `robotenis sim --log`
// that the firmware knows (no plant truth, no drive torque): t, motion_t, state, segment, the
// desired position, the position from the encoders (forward kinematics), the desired and
// measured angles, the rate estimate and the desired rate, the feed-forward torque and the
// velocity references. `robotenis identify --log FILE` reads it as it reads a simulation's log:
// the way to identify the robot's masses from the robot itself.
//
// The real-time loop never waits on the disk: push() copies the tick's record into a lock-free
// queue (firmware/core/spsc_queue.hpp, 4096 records: 4 s at 1 kHz) and returns; a thread of its
// own drains the queue, computes the forward kinematics and writes. A record that finds the
// queue full is counted and lost, never waited for; the log then has a gap in t, which identify
// names ("not evenly spaced", with the line), and close() reports the count.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "controller/controller.hpp"
#include "core/spsc_queue.hpp"
#include "kinematics/kinematics.hpp"

namespace robotenis::tools {

class RunLog {
 public:
  static constexpr std::size_t kQueueRecords = 4096;

  /// Creates `path` (its header written) and starts the writer. Allocates: call before the loop.
  /// @retval kIoError  the file cannot be created
  static Result<std::unique_ptr<RunLog>> open(const std::string& path, const RobotParams& params);
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  /// The real-time side: no allocation, no lock, no system call.
  void push(const ControllerTelemetry& t);

  /// Drains what is queued, stops the writer and closes the file.
  /// @retval kIoError  a write failed (the disk full, ...): the log is incomplete
  Result<void> close();

  std::uint64_t pushed() const { return pushed_; }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t written() const { return written_.load(std::memory_order_relaxed); }
  const std::string& path() const { return path_; }

 private:
  RunLog(std::string path, std::FILE* file, const RobotParams& params);
  void write_loop();
  void drain();
  void write_row(const ControllerTelemetry& t);

  std::string path_;
  std::FILE* file_;
  double period_s_;
  DeltaKinematics kin_;
  std::unique_ptr<SpscQueue<ControllerTelemetry, kQueueRecords>> queue_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> written_{0};
  std::uint64_t pushed_ = 0;   // the real-time side's own
  bool write_failed_ = false;  // the writer's own until it is joined
  bool closed_ = false;
  std::thread writer_;
};

}  // namespace robotenis::tools
