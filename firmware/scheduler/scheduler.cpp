#include "scheduler/scheduler.hpp"

namespace robotenis {

Scheduler::Scheduler(const Clock& clock, const SchedulerConfig& config) : clock_(clock), config_(config) {}

Result<std::size_t> Scheduler::add_task(const char* name, TaskFn fn, void* context, std::uint32_t divisor,
                                        std::uint32_t offset) {
  if (started_) {
    return Error{Status::kNotReady, 0, "task table frozen by start()"};
  }
  if (name == nullptr || fn == nullptr) {
    return Error{Status::kInvalidArgument, 0, name == nullptr ? "task name" : "task function"};
  }
  if (divisor == 0) {
    return Error{Status::kInvalidArgument, 0, "task rate divisor", 0.0, 1.0};
  }
  if (offset >= divisor) {
    return Error{Status::kInvalidArgument, 0, "task offset", static_cast<double>(offset),
                 static_cast<double>(divisor - 1)};
  }
  if (task_count_ >= kMaxTasks) {
    return Error{Status::kCapacityExceeded, 0, "task table", static_cast<double>(task_count_ + 1),
                 static_cast<double>(kMaxTasks)};
  }
  slots_[task_count_] = Slot{name, fn, context, divisor, offset};
  task_stats_[task_count_] = TaskStats{};
  return task_count_++;
}

Result<std::size_t> Scheduler::add_task(const char* name, Task& task, std::uint32_t divisor, std::uint32_t offset) {
  return add_task(name, &Scheduler::RunTaskObject, &task, divisor, offset);
}

Status Scheduler::RunTaskObject(void* context, const TickContext& tick) {
  return static_cast<Task*>(context)->run(tick);
}

Status Scheduler::start() {
  if (started_) {
    return Status::kNotReady;
  }
  if (config_.period_ns == 0) {
    return Status::kInvalidArgument;
  }
  started_ = true;
  return Status::kOk;
}

std::uint64_t Scheduler::budget_ns() const { return config_.budget_ns == 0 ? config_.period_ns : config_.budget_ns; }

std::uint64_t Scheduler::Elapsed(std::uint64_t from_ns, std::uint64_t to_ns) {
  if (to_ns < from_ns) {
    ++stats_.clock_regressions;
    return 0;
  }
  return to_ns - from_ns;
}

// The timeline is a grid of period-spaced expected starts, anchored at the
// first tick. A tick that starts after its deadline (expected start + one
// period) has missed at least one whole period: it is counted once, and the
// grid moves on by the whole periods it missed, so that one late interrupt is
// not counted again on every tick after it.
void Scheduler::TrackStart(std::uint64_t start_ns) {
  const std::uint64_t period_ns = config_.period_ns;
  if (!have_previous_start_) {
    expected_start_ns_ = start_ns;
  } else {
    const std::uint64_t interval_ns = Elapsed(previous_start_ns_, start_ns);
    if (start_ns >= previous_start_ns_) {
      stats_.interval.record(interval_ns);
      const std::uint64_t jitter_ns = interval_ns > period_ns ? interval_ns - period_ns : period_ns - interval_ns;
      if (jitter_ns > stats_.jitter_max_ns) {
        stats_.jitter_max_ns = jitter_ns;
      }
    }
  }
  if (start_ns > expected_start_ns_) {
    const std::uint64_t lateness_ns = start_ns - expected_start_ns_;
    if (lateness_ns > stats_.lateness_max_ns) {
      stats_.lateness_max_ns = lateness_ns;
    }
    if (lateness_ns > period_ns) {
      const std::uint64_t missed = lateness_ns / period_ns;
      ++stats_.late_starts;
      stats_.skipped_periods += missed;
      expected_start_ns_ += missed * period_ns;
    }
  }
  expected_start_ns_ += period_ns;
  previous_start_ns_ = start_ns;
  have_previous_start_ = true;
}

Status Scheduler::tick() {
  if (!started_) {
    return Status::kNotReady;
  }
  if (in_tick_) {
    ++stats_.reentries;
    return Status::kNotReady;
  }
  in_tick_ = true;

  const std::uint64_t start_ns = clock_.now_ns();
  TrackStart(start_ns);
  const TickContext context{next_tick_, start_ns, config_.period_ns};

  // One clock reading between consecutive tasks: the end of one task is the
  // start of the next, so the task times add up to the tick time exactly.
  std::uint64_t mark_ns = start_ns;
  for (std::size_t i = 0; i < task_count_; ++i) {
    const Slot& slot = slots_[i];
    if (slot.divisor > 1 && context.tick % slot.divisor != slot.offset) {  // no 64-bit division for every-tick tasks
      continue;
    }
    const Status status = slot.fn(slot.context, context);
    const std::uint64_t end_ns = clock_.now_ns();
    TaskStats& ts = task_stats_[i];
    ts.exec.record(Elapsed(mark_ns, end_ns));
    mark_ns = end_ns;
    if (status != Status::kOk) {
      ++ts.failures;
      ts.last_failure = status;
      ts.last_failure_tick = context.tick;
      ++stats_.task_failures;
    }
  }

  const std::uint64_t exec_ns = mark_ns >= start_ns ? mark_ns - start_ns : 0;
  stats_.exec.record(exec_ns);
  if (exec_ns > budget_ns()) {
    ++stats_.overruns;
  }
  ++stats_.ticks;
  ++next_tick_;
  in_tick_ = false;
  return Status::kOk;
}

const TaskStats* Scheduler::task_stats(std::size_t index) const {
  return index < task_count_ ? &task_stats_[index] : nullptr;
}

const char* Scheduler::task_name(std::size_t index) const { return index < task_count_ ? slots_[index].name : nullptr; }

void Scheduler::reset_stats() {
  stats_ = SchedulerStats{};
  for (TaskStats& ts : task_stats_) {
    ts = TaskStats{};
  }
}

}  // namespace robotenis
