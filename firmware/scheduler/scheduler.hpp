// The deterministic 1 ms scheduler of the control core, in the shape of a
// LinuxCNC HAL thread: a fixed table of functions run in table order, once
// per period, each at an integer fraction of the rate.
//
// tick() is written like the body of a timer interrupt: no heap, no locks,
// no blocking, no OS. On the board a real-time timer calls it every period;
// on the host the simulation calls it in lock step with the plant, after
// setting a SimulatedClock. Time comes only from the injected Clock.
//
// Life cycle: construct, add_task() for every task (init), start() freezes
// the table, then tick() once per period. Nothing allocates, ever.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/status.hpp"
#include "scheduler/clock.hpp"
#include "scheduler/perf_counter.hpp"

namespace robotenis {

/// Fixed capacity of the task table.
inline constexpr std::size_t kMaxTasks = 16;

/// [ns] The control period of the reference robot.
inline constexpr std::uint64_t kDefaultPeriod_ns = 1'000'000;

/// What a task learns about the tick it runs in.
struct TickContext {
  std::uint64_t tick = 0;       // index of the tick: 0 for the first tick after start()
  std::uint64_t time_ns = 0;    // [ns] clock reading at the start of the tick
  std::uint64_t period_ns = 0;  // [ns] the scheduler's period
};

/// A task as a plain function: `context` is the pointer given to add_task().
/// A captureless lambda converts to it. A status other than kOk is counted
/// in the task's statistics; the tick goes on with the next task.
using TaskFn = Status (*)(void* context, const TickContext& tick);

/// A task as an object, for components that prefer an interface.
class Task {
 public:
  virtual ~Task() = default;
  Status run(const TickContext& tick) { return DoRun(tick); }

 private:
  virtual Status DoRun(const TickContext& tick) = 0;
};

struct SchedulerConfig {
  std::uint64_t period_ns = kDefaultPeriod_ns;  // [ns] > 0
  std::uint64_t budget_ns = 0;                  // [ns] execution budget of a tick; 0 means the period
};

/// Per-task statistics. Reset by Scheduler::reset_stats().
struct TaskStats {
  PerfCounter exec;                     // execution time per run; exec.count = runs
  std::uint64_t failures = 0;           // runs that returned a status other than kOk
  Status last_failure = Status::kOk;    // status of the latest failed run
  std::uint64_t last_failure_tick = 0;  // tick index of the latest failed run
};

/// Scheduler-wide statistics. Reset by Scheduler::reset_stats().
struct SchedulerStats {
  std::uint64_t ticks = 0;              // ticks run
  PerfCounter exec;                     // execution time of a whole tick (all due tasks)
  PerfCounter interval;                 // time from one tick start to the next
  std::uint64_t jitter_max_ns = 0;      // largest |interval - period|
  std::uint64_t overruns = 0;           // ticks whose execution exceeded the budget
  std::uint64_t late_starts = 0;        // ticks that started after their deadline
                                        // (expected start + period)
  std::uint64_t skipped_periods = 0;    // whole periods lost by late starts
  std::uint64_t lateness_max_ns = 0;    // largest delay of a start after its expected start
  std::uint64_t task_failures = 0;      // failed task runs, all tasks together
  std::uint64_t clock_regressions = 0;  // clock readings earlier than the one before
  std::uint64_t reentries = 0;          // tick() calls refused because a tick was running
};

class Scheduler {
 public:
  /// `clock` must outlive the scheduler. The config is checked by start().
  explicit Scheduler(const Clock& clock, const SchedulerConfig& config = SchedulerConfig{});

  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  /// Appends a task to the table; it runs on the ticks where
  /// tick % divisor == offset, after the tasks added before it.
  /// `name` must be a string literal (it is not copied).
  /// @return the task's index in the table (for task_stats(), task_name())
  /// @retval kInvalidArgument  name or fn is null, divisor is 0, or offset >= divisor
  /// @retval kCapacityExceeded the table already holds kMaxTasks tasks
  /// @retval kNotReady         start() was called: the table is frozen
  Result<std::size_t> add_task(const char* name, TaskFn fn, void* context, std::uint32_t divisor = 1,
                               std::uint32_t offset = 0);

  /// The same for a Task object, which must outlive the scheduler.
  Result<std::size_t> add_task(const char* name, Task& task, std::uint32_t divisor = 1, std::uint32_t offset = 0);

  /// Freezes the table; the next tick() is tick 0.
  /// @retval kOk
  /// @retval kInvalidArgument  config.period_ns is 0
  /// @retval kNotReady         already started
  Status start();

  bool started() const { return started_; }

  /// One period: runs the due tasks in table order and measures them.
  /// Task failures, overruns and late starts go to the statistics.
  /// @retval kOk
  /// @retval kNotReady  not started, or called while a tick runs (counted as a
  ///                    reentry); nothing is run
  Status tick();

  const SchedulerStats& stats() const { return stats_; }

  /// nullptr when `index` >= task_count().
  const TaskStats* task_stats(std::size_t index) const;
  const char* task_name(std::size_t index) const;
  std::size_t task_count() const { return task_count_; }

  /// Zeroes all statistics. The timeline (tick index, expected next start,
  /// previous start) is kept, so the next interval is measured correctly.
  void reset_stats();

  const SchedulerConfig& config() const { return config_; }
  /// [ns] The budget in force: config.budget_ns, or the period when it is 0.
  std::uint64_t budget_ns() const;

 private:
  struct Slot {
    const char* name = nullptr;
    TaskFn fn = nullptr;
    void* context = nullptr;
    std::uint32_t divisor = 1;
    std::uint32_t offset = 0;
  };

  static Status RunTaskObject(void* context, const TickContext& tick);
  /// [ns] to - from, or 0 (counted) when the clock went backwards.
  std::uint64_t Elapsed(std::uint64_t from_ns, std::uint64_t to_ns);
  void TrackStart(std::uint64_t start_ns);

  const Clock& clock_;
  SchedulerConfig config_;
  std::array<Slot, kMaxTasks> slots_{};
  std::array<TaskStats, kMaxTasks> task_stats_{};
  std::size_t task_count_ = 0;
  bool started_ = false;
  bool in_tick_ = false;
  bool have_previous_start_ = false;
  std::uint64_t next_tick_ = 0;
  std::uint64_t expected_start_ns_ = 0;  // expected start of the next tick
  std::uint64_t previous_start_ns_ = 0;
  SchedulerStats stats_{};
};

}  // namespace robotenis
