// The 1 ms scheduler: rates and order, execution-time measurement against a
// simulated clock the tasks advance by known amounts, overruns, late starts,
// the task table's errors, and no allocation across 100 000 ticks.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>
#include <vector>

#include "scheduler/clock.hpp"
#include "scheduler/scheduler.hpp"
#include "support/alloc_counter.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::Result;
using robotenis::Scheduler;
using robotenis::SchedulerConfig;
using robotenis::SchedulerStats;
using robotenis::SimulatedClock;
using robotenis::Status;
using robotenis::Task;
using robotenis::TaskStats;
using robotenis::TickContext;
using robotenis::test::AllocCounter;
using robotenis::test::AllocScope;

namespace {

constexpr std::uint64_t kUs = 1'000;
constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint64_t kPeriod = kMs;

// Keeps the compiler from removing a new/delete pair whose result is unused.
void* volatile g_sink = nullptr;
void keep(void* p) { g_sink = p; }

Status do_nothing(void*, const TickContext&) { return Status::kOk; }

std::size_t add_ok(Scheduler& s, const char* name, robotenis::TaskFn fn, void* ctx, std::uint32_t divisor = 1,
                   std::uint32_t offset = 0) {
  const Result<std::size_t> r = s.add_task(name, fn, ctx, divisor, offset);
  CHECK_TRUE(r.ok());
  return r.value();
}

void start_ok(Scheduler& s) { CHECK_TRUE(s.start() == Status::kOk); }

// Runs ticks starting at the given times.
template <std::size_t N>
void tick_at(Scheduler& s, SimulatedClock& clock, const std::array<std::uint64_t, N>& starts_ns) {
  for (const std::uint64_t t : starts_ns) {
    clock.set_ns(t);
    CHECK_TRUE(s.tick() == Status::kOk);
  }
}

// Runs `n` ticks the way a periodic timer does: tick k starts at its slot
// k * period, or as soon as the previous tick ends when it ran past the slot.
void tick_periodic(Scheduler& s, SimulatedClock& clock, std::uint64_t n, std::uint64_t t0_ns = 0) {
  for (std::uint64_t k = 0; k < n; ++k) {
    clock.set_ns(std::max(clock.now_ns(), t0_ns + k * kPeriod));
    CHECK_TRUE(s.tick() == Status::kOk);
  }
}

// ---- Rates and order --------------------------------------------------------

struct Event {
  std::uint64_t tick;
  std::size_t task;
  bool operator==(const Event& o) const { return tick == o.tick && task == o.task; }
};

struct Recorder {
  std::vector<Event>* log;
  std::vector<TickContext>* contexts;  // filled by task 0 only
  std::size_t id;
};

Status record(void* ctx, const TickContext& t) {
  auto* r = static_cast<Recorder*>(ctx);
  r->log->push_back(Event{t.tick, r->id});
  if (r->id == 0) {
    r->contexts->push_back(t);
  }
  return Status::kOk;
}

}  // namespace

TEST_GROUP(SchedulerOrder){};

TEST(SchedulerOrder, TasksRunAtTheirRatesInTableOrder) {
  SimulatedClock clock(5'000 * kMs);
  Scheduler s(clock);
  struct Rate {
    std::uint32_t divisor, offset;
  };
  const std::array<Rate, 5> rates{{{1, 0}, {2, 1}, {5, 3}, {3, 0}, {10, 9}}};
  constexpr std::uint64_t kTicks = 1'000;
  std::vector<Event> log;
  std::vector<TickContext> contexts;
  log.reserve(4'000);
  contexts.reserve(kTicks);
  std::array<Recorder, 5> rec{};
  for (std::size_t i = 0; i < rates.size(); ++i) {
    rec[i] = Recorder{&log, &contexts, i};
    CHECK_EQUAL(i, add_ok(s, "recorder", &record, &rec[i], rates[i].divisor, rates[i].offset));
  }
  start_ok(s);
  tick_periodic(s, clock, kTicks, 5'000 * kMs);

  // Expected: each task's ticks as an arithmetic progression offset, offset +
  // divisor, ..., merged by tick, then by table position.
  std::vector<Event> expected;
  for (std::size_t i = 0; i < rates.size(); ++i) {
    for (std::uint64_t k = rates[i].offset; k < kTicks; k += rates[i].divisor) {
      expected.push_back(Event{k, i});
    }
  }
  std::sort(expected.begin(), expected.end(),
            [](const Event& a, const Event& b) { return a.tick != b.tick ? a.tick < b.tick : a.task < b.task; });
  // 1000 + 500 + 200 + 334 + 100 runs.
  CHECK_EQUAL(2'134U, expected.size());
  CHECK_EQUAL(expected.size(), log.size());
  CHECK_TRUE(expected == log);

  CHECK_EQUAL(334U, s.task_stats(3)->exec.count);
  CHECK_EQUAL(100U, s.task_stats(4)->exec.count);
  CHECK_EQUAL(kTicks, s.stats().ticks);

  // The context of every tick: its index, its start time, the period.
  CHECK_EQUAL(kTicks, contexts.size());
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    CHECK_EQUAL(k, contexts[k].tick);
    CHECK_EQUAL(5'000 * kMs + k * kMs, contexts[k].time_ns);
    CHECK_EQUAL(kPeriod, contexts[k].period_ns);
  }
}

TEST(SchedulerOrder, TaskObjectsRunLikeFunctions) {
  struct Counter final : Task {
    std::uint64_t runs = 0;
    std::uint64_t last_tick = 0;

   private:
    Status DoRun(const TickContext& t) override {
      ++runs;
      last_tick = t.tick;
      return Status::kOk;
    }
  };
  SimulatedClock clock;
  Scheduler s(clock);
  Counter every, fourth;
  CHECK_TRUE(s.add_task("every", every).ok());
  CHECK_TRUE(s.add_task("fourth", fourth, 4, 2).ok());
  STRCMP_EQUAL("fourth", s.task_name(1));
  CHECK_TRUE(s.task_name(2) == nullptr);
  CHECK_TRUE(s.task_stats(2) == nullptr);
  start_ok(s);
  tick_periodic(s, clock, 40);
  CHECK_EQUAL(40U, every.runs);
  CHECK_EQUAL(10U, fourth.runs);  // ticks 2, 6, ..., 38
  CHECK_EQUAL(38U, fourth.last_tick);
}

// ---- Execution time ---------------------------------------------------------

namespace {

struct Work {
  SimulatedClock* clock;
  std::array<std::uint64_t, 3> cycle_ns;  // advances by cycle_ns[tick % 3]
};

Status work(void* ctx, const TickContext& t) {
  auto* w = static_cast<Work*>(ctx);
  w->clock->advance_ns(w->cycle_ns[t.tick % 3]);
  return Status::kOk;
}

}  // namespace

TEST_GROUP(SchedulerTiming) { SimulatedClock clock; };

TEST(SchedulerTiming, TaskAndTickTimesAreExactlyWhatTheTasksTook) {
  Scheduler s(clock);
  Work a{&clock, {10 * kUs, 20 * kUs, 60 * kUs}};
  Work b{&clock, {200 * kUs, 200 * kUs, 200 * kUs}};
  Work c{&clock, {0, 0, 0}};
  add_ok(s, "a", &work, &a);
  add_ok(s, "b", &work, &b, 2, 0);
  add_ok(s, "c", &work, &c);
  start_ok(s);
  constexpr std::uint64_t kTicks = 600;
  tick_periodic(s, clock, kTicks);

  const TaskStats& ta = *s.task_stats(0);
  CHECK_EQUAL(kTicks, ta.exec.count);
  CHECK_EQUAL(10 * kUs, ta.exec.min_ns);
  CHECK_EQUAL(60 * kUs, ta.exec.max_ns);
  CHECK_EQUAL(30 * kUs, ta.exec.mean_ns());  // (10 + 20 + 60) / 3
  CHECK_EQUAL(60 * kUs, ta.exec.last_ns);    // tick 599: 599 % 3 == 2

  const TaskStats& tb = *s.task_stats(1);
  CHECK_EQUAL(kTicks / 2, tb.exec.count);
  CHECK_EQUAL(200 * kUs, tb.exec.min_ns);
  CHECK_EQUAL(200 * kUs, tb.exec.max_ns);
  CHECK_EQUAL(200 * kUs, tb.exec.mean_ns());

  const TaskStats& tc = *s.task_stats(2);
  CHECK_EQUAL(kTicks, tc.exec.count);
  CHECK_EQUAL(0U, tc.exec.max_ns);

  // Whole ticks: odd ticks run a alone (10, 20 or 60 us), even ticks a + b.
  const SchedulerStats& st = s.stats();
  CHECK_EQUAL(kTicks, st.exec.count);
  CHECK_EQUAL(10 * kUs, st.exec.min_ns);
  CHECK_EQUAL(260 * kUs, st.exec.max_ns);
  CHECK_EQUAL(130 * kUs, st.exec.mean_ns());  // 30 us + 200 us / 2
  CHECK_EQUAL(60 * kUs, st.exec.last_ns);
  CHECK_EQUAL(ta.exec.sum_ns + tb.exec.sum_ns + tc.exec.sum_ns, st.exec.sum_ns);
  CHECK_EQUAL(0U, st.overruns);
  CHECK_EQUAL(0U, st.late_starts);
  CHECK_EQUAL(0U, st.clock_regressions);
}

TEST(SchedulerTiming, IntervalBetweenTickStartsAndJitter) {
  Scheduler s(clock);
  add_ok(s, "idle", &do_nothing, nullptr);
  start_ok(s);
  tick_at(s, clock, std::array<std::uint64_t, 5>{0, 1'000 * kUs, 2'100 * kUs, 2'900 * kUs, 3'900 * kUs});
  const SchedulerStats& st = s.stats();
  CHECK_EQUAL(4U, st.interval.count);  // no interval before the first tick
  CHECK_EQUAL(800 * kUs, st.interval.min_ns);
  CHECK_EQUAL(1'100 * kUs, st.interval.max_ns);
  CHECK_EQUAL(975 * kUs, st.interval.mean_ns());  // 3.9 ms / 4
  CHECK_EQUAL(1'000 * kUs, st.interval.last_ns);
  CHECK_EQUAL(200 * kUs, st.jitter_max_ns);
  CHECK_EQUAL(100 * kUs, st.lateness_max_ns);  // tick 2 at 2.1 ms
  CHECK_EQUAL(0U, st.late_starts);
}

// ---- Overruns and late starts -----------------------------------------------

namespace {

struct Scripted {
  SimulatedClock* clock;
  std::uint64_t default_ns;
  std::array<std::pair<std::uint64_t, std::uint64_t>, 6> at;  // (tick, duration)
};

Status scripted(void* ctx, const TickContext& t) {
  auto* w = static_cast<Scripted*>(ctx);
  std::uint64_t d = w->default_ns;
  for (const auto& [tick, ns] : w->at) {
    if (ns != 0 && tick == t.tick) {
      d = ns;
    }
  }
  w->clock->advance_ns(d);
  return Status::kOk;
}

}  // namespace

TEST(SchedulerTiming, OneOverrunPerOverrunningTick) {
  Scheduler s(clock);
  // Ticks 10, 20, 25: one task alone takes 1.2 ms. Tick 30: two tasks of
  // 0.6 ms each, neither over budget alone. Tick 40: exactly the budget.
  Scripted p{
      &clock,
      100 * kUs,
      {{{10, 1'200 * kUs}, {20, 1'200 * kUs}, {25, 1'200 * kUs}, {30, 600 * kUs}, {40, 1'000 * kUs - 50 * kUs}}}};
  Scripted q{&clock, 50 * kUs, {{{30, 600 * kUs}}}};
  add_ok(s, "p", &scripted, &p);
  add_ok(s, "q", &scripted, &q);
  start_ok(s);
  tick_periodic(s, clock, 100);
  const SchedulerStats& st = s.stats();
  CHECK_EQUAL(4U, st.overruns);
  CHECK_EQUAL(1'250 * kUs, st.exec.max_ns);  // tick 10: 1.2 ms + 0.05 ms
  CHECK_EQUAL(1'200 * kUs, s.task_stats(0)->exec.max_ns);
  CHECK_EQUAL(600 * kUs, s.task_stats(1)->exec.max_ns);
  // The tick after an overrun starts 0.25 ms late: not a late start.
  CHECK_EQUAL(0U, st.late_starts);
  CHECK_EQUAL(250 * kUs, st.lateness_max_ns);
}

TEST(SchedulerTiming, ConfigurableBudget) {
  SchedulerConfig cfg;
  cfg.budget_ns = 500 * kUs;
  Scheduler s(clock, cfg);
  CHECK_EQUAL(500 * kUs, s.budget_ns());
  Scripted p{&clock, 400 * kUs, {{{3, 600 * kUs}, {7, 501 * kUs}, {8, 500 * kUs}}}};
  add_ok(s, "p", &scripted, &p);
  start_ok(s);
  tick_periodic(s, clock, 10);
  CHECK_EQUAL(2U, s.stats().overruns);  // ticks 3 and 7; tick 8 uses exactly the budget
}

TEST(SchedulerTiming, DefaultBudgetIsThePeriod) {
  SchedulerConfig cfg;
  cfg.period_ns = 2 * kMs;
  Scheduler s(clock, cfg);
  CHECK_EQUAL(2 * kMs, s.budget_ns());
}

TEST(SchedulerTiming, LateStartsCountedOnceAndTheGridResyncs) {
  Scheduler s(clock);
  add_ok(s, "idle", &do_nothing, nullptr);
  start_ok(s);
  // Expected starts 0, 1, 2, 3 ...; tick 3 comes 1.5 periods late (slot 3
  // lost), tick 7 2.2 periods late (slots 8 and 9 lost).
  tick_at(s, clock,
          std::array<std::uint64_t, 9>{0, 1'000 * kUs, 2'000 * kUs, 4'500 * kUs, 5'000 * kUs, 6'900 * kUs, 7'000 * kUs,
                                       10'200 * kUs, 11'000 * kUs});
  const SchedulerStats& st = s.stats();
  CHECK_EQUAL(2U, st.late_starts);
  CHECK_EQUAL(3U, st.skipped_periods);
  CHECK_EQUAL(2'200 * kUs, st.lateness_max_ns);
  CHECK_EQUAL(100 * kUs, st.interval.min_ns);
  CHECK_EQUAL(3'200 * kUs, st.interval.max_ns);
  CHECK_EQUAL(2'200 * kUs, st.jitter_max_ns);
  CHECK_EQUAL(0U, st.overruns);
}

TEST(SchedulerTiming, ExactlyOnePeriodLateIsNotALateStart) {
  Scheduler s(clock);
  add_ok(s, "idle", &do_nothing, nullptr);
  start_ok(s);
  tick_at(s, clock, std::array<std::uint64_t, 3>{0, 1'000 * kUs, 3'000 * kUs});
  CHECK_EQUAL(0U, s.stats().late_starts);
  CHECK_EQUAL(1'000 * kUs, s.stats().lateness_max_ns);
  tick_at(s, clock, std::array<std::uint64_t, 1>{4'000 * kUs + 1});  // expected 3 ms
  CHECK_EQUAL(1U, s.stats().late_starts);
}

TEST(SchedulerTiming, ClockGoingBackwardsIsCountedNotTrusted) {
  Scheduler s(clock);
  struct Back {
    SimulatedClock* clock;
  } back{&clock};
  add_ok(
      s, "back",
      [](void* ctx, const TickContext&) {
        auto* b = static_cast<Back*>(ctx);
        b->clock->set_ns(b->clock->now_ns() - 5 * kUs);
        return Status::kOk;
      },
      &back);
  start_ok(s);
  tick_at(s, clock, std::array<std::uint64_t, 2>{1'000 * kUs, 2'000 * kUs});
  CHECK_EQUAL(2U, s.stats().clock_regressions);
  CHECK_EQUAL(0U, s.task_stats(0)->exec.max_ns);
  CHECK_EQUAL(0U, s.stats().exec.max_ns);
  // A tick that starts before the previous one: no interval recorded.
  tick_at(s, clock, std::array<std::uint64_t, 1>{1'500 * kUs});
  CHECK_EQUAL(4U, s.stats().clock_regressions);
  CHECK_EQUAL(1U, s.stats().interval.count);
}

// ---- Failures, reentry, reset ----------------------------------------------

TEST(SchedulerTiming, TaskFailuresAreCountedAndTheTickGoesOn) {
  Scheduler s(clock);
  add_ok(
      s, "flaky",
      [](void*, const TickContext& t) {
        if (t.tick % 3 == 0) {
          return Status::kFault;
        }
        if (t.tick % 7 == 0) {
          return Status::kTimeout;
        }
        return Status::kOk;
      },
      nullptr);
  add_ok(s, "after", &do_nothing, nullptr);
  start_ok(s);
  tick_periodic(s, clock, 100);
  // Multiples of 3 or 7 in 0..99: 34 + 15 - 5 (multiples of 21).
  const TaskStats& f = *s.task_stats(0);
  CHECK_EQUAL(44U, f.failures);
  CHECK_TRUE(f.last_failure == Status::kFault);
  CHECK_EQUAL(99U, f.last_failure_tick);
  CHECK_EQUAL(0U, s.task_stats(1)->failures);
  CHECK_EQUAL(100U, s.task_stats(1)->exec.count);
  CHECK_EQUAL(44U, s.stats().task_failures);
}

TEST(SchedulerTiming, TickInsideATickIsRefusedAndCounted) {
  struct Nested {
    Scheduler* s;
    Status inner = Status::kOk;
  };
  Scheduler s(clock);
  Nested n{&s};
  add_ok(
      s, "nested",
      [](void* ctx, const TickContext&) {
        auto* p = static_cast<Nested*>(ctx);
        p->inner = p->s->tick();
        return Status::kOk;
      },
      &n);
  start_ok(s);
  tick_periodic(s, clock, 3);
  CHECK_TRUE(n.inner == Status::kNotReady);
  CHECK_EQUAL(3U, s.stats().reentries);
  CHECK_EQUAL(3U, s.stats().ticks);
  CHECK_EQUAL(3U, s.task_stats(0)->exec.count);
}

TEST(SchedulerTiming, ResetZeroesStatisticsButKeepsTheTimeline) {
  Scheduler s(clock);
  Work a{&clock, {10 * kUs, 10 * kUs, 10 * kUs}};
  add_ok(s, "a", &work, &a);
  add_ok(
      s, "fail", [](void*, const TickContext&) { return Status::kFault; }, nullptr);
  start_ok(s);
  tick_periodic(s, clock, 10);
  s.reset_stats();
  CHECK_EQUAL(0U, s.stats().ticks);
  CHECK_EQUAL(0U, s.stats().exec.count);
  CHECK_EQUAL(0U, s.stats().interval.count);
  CHECK_EQUAL(0U, s.stats().task_failures);
  CHECK_EQUAL(0U, s.task_stats(0)->exec.count);
  CHECK_EQUAL(0U, s.task_stats(0)->exec.max_ns);
  CHECK_EQUAL(0U, s.task_stats(1)->failures);
  clock.set_ns(10 * kMs);
  CHECK_TRUE(s.tick() == Status::kOk);
  CHECK_EQUAL(1U, s.stats().interval.count);
  CHECK_EQUAL(1 * kMs, s.stats().interval.last_ns);
  CHECK_EQUAL(0U, s.stats().lateness_max_ns);  // the grid continued: tick 10 at 10 ms
  CHECK_EQUAL(1U, s.task_stats(1)->failures);
  CHECK_EQUAL(10U, s.task_stats(1)->last_failure_tick);
}

// ---- Task table errors ------------------------------------------------------

TEST_GROUP(SchedulerTable) { SimulatedClock clock; };

TEST(SchedulerTable, FullTableIsRejected) {
  Scheduler s(clock);
  for (std::size_t i = 0; i < robotenis::kMaxTasks; ++i) {
    CHECK_EQUAL(i, add_ok(s, "t", &do_nothing, nullptr));
  }
  const Result<std::size_t> r = s.add_task("one too many", &do_nothing, nullptr);
  CHECK_TRUE(r.status() == Status::kCapacityExceeded);
  CHECK_EQUAL(robotenis::kMaxTasks, s.task_count());
}

TEST(SchedulerTable, BadArgumentsAreRejected) {
  Scheduler s(clock);
  CHECK_TRUE(s.add_task("zero", &do_nothing, nullptr, 0).status() == Status::kInvalidArgument);
  CHECK_TRUE(s.add_task("offset", &do_nothing, nullptr, 4, 4).status() == Status::kInvalidArgument);
  CHECK_TRUE(s.add_task(nullptr, &do_nothing, nullptr).status() == Status::kInvalidArgument);
  CHECK_TRUE(s.add_task("fn", nullptr, nullptr).status() == Status::kInvalidArgument);
  const Result<std::size_t> r = s.add_task("zero", &do_nothing, nullptr, 0);
  STRCMP_EQUAL("task rate divisor", r.error().what);
  CHECK_EQUAL(0U, s.task_count());
  CHECK_EQUAL(0U, add_ok(s, "fine", &do_nothing, nullptr, 4, 3));
}

TEST(SchedulerTable, TableIsFrozenByStart) {
  Scheduler s(clock);
  add_ok(s, "t", &do_nothing, nullptr);
  CHECK_FALSE(s.started());
  start_ok(s);
  CHECK_TRUE(s.started());
  CHECK_TRUE(s.add_task("late", &do_nothing, nullptr).status() == Status::kNotReady);
  CHECK_EQUAL(1U, s.task_count());
  CHECK_TRUE(s.start() == Status::kNotReady);
}

TEST(SchedulerTable, TickBeforeStartRunsNothing) {
  Scheduler s(clock);
  std::uint64_t runs = 0;
  add_ok(
      s, "count",
      [](void* ctx, const TickContext&) {
        ++*static_cast<std::uint64_t*>(ctx);
        return Status::kOk;
      },
      &runs);
  CHECK_TRUE(s.tick() == Status::kNotReady);
  CHECK_EQUAL(0U, runs);
  CHECK_EQUAL(0U, s.stats().ticks);
}

TEST(SchedulerTable, ZeroPeriodIsRejectedByStart) {
  SchedulerConfig cfg;
  cfg.period_ns = 0;
  Scheduler s(clock, cfg);
  CHECK_TRUE(s.start() == Status::kInvalidArgument);
  CHECK_FALSE(s.started());
  CHECK_TRUE(s.tick() == Status::kNotReady);
}

// ---- Allocation -------------------------------------------------------------

TEST_GROUP(AllocCounter){};

TEST(AllocCounter, CountsOnePlainNew) {
  AllocCounter::arm();
  int* p = new int(7);
  keep(p);
  AllocCounter::disarm();
  CHECK_EQUAL(1U, AllocCounter::count());
  CHECK_EQUAL(sizeof(int), AllocCounter::bytes());
  delete p;
  CHECK_EQUAL(0U, AllocCounter::frees());  // disarmed
}

TEST(AllocCounter, CountsEveryFormOfNew) {
  struct alignas(64) Wide {
    char c[64];
  };
  AllocCounter::arm();
  int* a = new int[3];
  keep(a);
  int* b = new (std::nothrow) int(1);
  keep(b);
  int* c = new (std::nothrow) int[2];
  keep(c);
  Wide* d = new Wide;
  keep(d);
  Wide* e = new Wide[2];
  keep(e);
  Wide* f = new (std::nothrow) Wide;
  keep(f);
  void* g = ::operator new(24);
  keep(g);
  const std::uint64_t allocs = AllocCounter::count();
  const bool aligned = reinterpret_cast<std::uintptr_t>(d) % 64 == 0 && reinterpret_cast<std::uintptr_t>(e) % 64 == 0 &&
                       reinterpret_cast<std::uintptr_t>(f) % 64 == 0;
  delete[] a;
  delete b;
  delete[] c;
  delete d;
  delete[] e;
  delete f;
  ::operator delete(g);
  AllocCounter::disarm();
  CHECK_EQUAL(7U, allocs);
  CHECK_EQUAL(7U, AllocCounter::frees());
  CHECK_TRUE(aligned);
}

TEST(AllocCounter, CountsTheStandardLibrary) {
  std::uint64_t n = 0;
  {
    AllocScope scope;
    std::vector<int> v(100);
    keep(v.data());
    n = scope.count();
  }
  CHECK_EQUAL(1U, n);
  CHECK_FALSE(AllocCounter::armed());
}

TEST(AllocCounter, DisarmedCountsNothingAndArmZeroes) {
  AllocCounter::arm();
  int* q = new int(1);
  keep(q);
  delete q;
  AllocCounter::disarm();
  int* p = new int(2);
  keep(p);
  delete p;
  CHECK_EQUAL(1U, AllocCounter::count());
  AllocCounter::arm();
  AllocCounter::disarm();
  CHECK_EQUAL(0U, AllocCounter::count());
}

namespace {

// The controller's shape: six tasks at their rates, doing a little work.
struct Stage {
  SimulatedClock* clock;
  std::uint64_t work_ns;
  std::uint64_t overrun_tick;  // tick at which this stage takes 1.5 ms
};

Status stage(void* ctx, const TickContext& t) {
  auto* st = static_cast<Stage*>(ctx);
  st->clock->advance_ns(t.tick == st->overrun_tick ? 1'500 * kUs : st->work_ns);
  return t.tick % 1'000 == 999 ? Status::kTimeout : Status::kOk;
}

struct Telemetry {
  const Scheduler* s;
  SchedulerStats copy;
  TaskStats first;
};

Status telemetry(void* ctx, const TickContext&) {
  auto* tm = static_cast<Telemetry*>(ctx);
  tm->copy = tm->s->stats();
  tm->first = *tm->s->task_stats(0);
  return Status::kOk;
}

}  // namespace

TEST(AllocCounter, NoAllocationIn100000SchedulerTicks) {
  SimulatedClock clock;
  Scheduler s(clock);
  constexpr std::uint64_t kNever = ~std::uint64_t{0};
  Stage trajectory{&clock, 20 * kUs, kNever};
  Stage dynamics{&clock, 80 * kUs, 50'000};
  Stage control{&clock, 10 * kUs, kNever};
  Stage drive{&clock, 30 * kUs, kNever};
  Stage supervision{&clock, 5 * kUs, kNever};
  Telemetry tm{&s, {}, {}};
  add_ok(s, "trajectory", &stage, &trajectory);
  add_ok(s, "inverse dynamics", &stage, &dynamics);
  add_ok(s, "control law", &stage, &control);
  add_ok(s, "drive write", &stage, &drive);
  add_ok(s, "supervision", &stage, &supervision, 10, 0);
  add_ok(s, "telemetry", &telemetry, &tm, 10, 5);
  start_ok(s);

  constexpr std::uint64_t kTicks = 100'000;
  std::uint64_t refused = 0;
  AllocCounter::arm();
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    // From tick 70 000 on, the ticks come 2.5 periods behind their slots.
    const std::uint64_t slot_ns = k * kPeriod + (k >= 70'000 ? 2'500 * kUs : 0);
    clock.set_ns(std::max(clock.now_ns(), slot_ns));
    if (s.tick() != Status::kOk) {
      ++refused;
    }
  }
  AllocCounter::disarm();

  CHECK_EQUAL(0U, AllocCounter::count());
  CHECK_EQUAL(0U, refused);
  // The hot paths really ran while armed.
  CHECK_EQUAL(kTicks, s.stats().ticks);
  CHECK_EQUAL(1U, s.stats().overruns);
  CHECK_EQUAL(1U, s.stats().late_starts);
  CHECK_EQUAL(400U, s.stats().task_failures);  // 4 stages x 100 failing ticks (supervision
                                               // runs on ticks ending in 0, never on ...999)
  CHECK_EQUAL(kTicks / 10, s.task_stats(5)->exec.count);
  CHECK_EQUAL(99'995U, tm.copy.ticks);        // telemetry last ran in tick 99 995
  CHECK_EQUAL(99'996U, tm.first.exec.count);  // trajectory ran before it in that tick
}

TEST(AllocCounter, SeesATaskThatAllocates) {
  SimulatedClock clock;
  Scheduler s(clock);
  add_ok(
      s, "allocates",
      [](void*, const TickContext&) {
        int* p = new int(0);
        keep(p);
        delete p;
        return Status::kOk;
      },
      nullptr, 2, 0);
  start_ok(s);
  AllocCounter::arm();
  for (std::uint64_t k = 0; k < 1'000; ++k) {
    clock.set_ns(k * kPeriod);
    (void)s.tick();
  }
  AllocCounter::disarm();
  CHECK_EQUAL(500U, AllocCounter::count());
}
