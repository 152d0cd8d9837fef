// The lock-free single-producer / single-consumer queue run-time targets enter
// the core through: its bounds on one thread, and a producer thread against the
// consumer (the receiver against the tick), every value through once, in order.
// Under ThreadSanitizer (`make tsan`) this is also the check of its ordering.
#include <atomic>
#include <cstdint>
#include <thread>

#include "core/spsc_queue.hpp"
#include "planning/target.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::SpscQueue;
using robotenis::TargetInbox;
using robotenis::TargetRequest;

TEST_GROUP(SpscQueue){};

TEST(SpscQueue, FillsToItsCapacityRefusesAndCountsTheRestAndKeepsTheOrder) {
  SpscQueue<int, 4> q;
  CHECK(q.empty());
  for (int i = 0; i < 4; ++i) CHECK(q.push(i));
  CHECK(!q.push(99));
  CHECK(!q.push(100));
  CHECK_EQUAL(2U, q.refused());
  CHECK_EQUAL(4U, q.size());
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    CHECK(q.pop(v));
    CHECK_EQUAL(i, v);
  }
  CHECK(!q.pop(v));
  // Around the wrap of the indices' storage, again and again.
  for (int i = 0; i < 1000; ++i) {
    CHECK(q.push(i));
    CHECK(q.push(-i));
    CHECK(q.pop(v));
    CHECK_EQUAL(i, v);
    CHECK(q.pop(v));
    CHECK_EQUAL(-i, v);
  }
  CHECK_EQUAL(2U, q.refused());
}

TEST(SpscQueue, AProducerThreadAndTheConsumerPassEveryTargetOnceInOrder) {
  static TargetInbox inbox;  // 16 targets: the producer often finds it full and retries
  constexpr std::uint32_t kCount = 20000;
  std::atomic<bool> go{false};
  std::thread producer([&] {
    while (!go.load(std::memory_order_acquire)) {
    }
    for (std::uint32_t i = 1; i <= kCount; ++i) {
      TargetRequest r;
      r.id = i;
      r.t_arrive_s = static_cast<double>(i) * 1e-3;
      r.p_m = robotenis::Vec3(static_cast<double>(i), -static_cast<double>(i), 0.5);
      while (!inbox.push(r)) std::this_thread::yield();
    }
  });
  go.store(true, std::memory_order_release);
  std::uint32_t expected = 1;
  bool intact = true;
  TargetRequest r;
  while (expected <= kCount) {
    if (!inbox.pop(r)) {
      std::this_thread::yield();  // two cores shared with other work: let the producer run
      continue;
    }
    // The whole record arrives with its index: no torn or stale element.
    intact = intact && r.id == expected && r.t_arrive_s == static_cast<double>(expected) * 1e-3 &&
             r.p_m.x() == static_cast<double>(expected) && r.p_m.y() == -static_cast<double>(expected);
    ++expected;
  }
  producer.join();
  CHECK(intact);
  CHECK_EQUAL(kCount + 1, expected);
  CHECK(inbox.empty());
  CHECK(inbox.refused() > 0U);  // it was full at times: the bound was exercised
}
