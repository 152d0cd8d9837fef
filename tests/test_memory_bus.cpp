// The in-process CAN bus: delivery to every other endpoint, timestamps from the
// injected bus time, ordering, each fault kind, bus-off, overflow counting and
// the bits counted on the wire.
#include <array>
#include <cstdint>

#include "drivers/can/can_frame.hpp"
#include "drivers/can/memory_bus.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::Status;
using robotenis::can::ErrorState;
using robotenis::can::FaultAction;
using robotenis::can::FaultRule;
using robotenis::can::Frame;
using robotenis::can::FrameFormat;
using robotenis::can::MemoryBus;

namespace {

Frame frame(std::uint32_t id, std::uint8_t first_byte = 0, std::uint8_t dlc = 2) {
  Frame f;
  f.id = id;
  f.dlc = dlc;
  f.data[0] = first_byte;
  f.data[1] = 0xA5;
  return f;
}

#define STATUS_EQUAL(expected, actual) LONGS_EQUAL(static_cast<int>(expected), static_cast<int>(actual))

}  // namespace

TEST_GROUP(MemoryBus){};

TEST(MemoryBus, DeliversToEveryOtherEndpointButNotTheSender) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach();
  auto& c = bus.attach();
  LONGS_EQUAL(3, bus.endpoint_count());
  STATUS_EQUAL(Status::kOk, a.send(frame(0x181, 7)));
  Frame got;
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0x181, got.id);
  LONGS_EQUAL(7, got.data[0]);
  LONGS_EQUAL(0xA5, got.data[1]);
  LONGS_EQUAL(2, got.dlc);
  STATUS_EQUAL(Status::kOk, c.receive(got));
  LONGS_EQUAL(0x181, got.id);
  STATUS_EQUAL(Status::kWouldBlock, a.receive(got));  // no loopback
  STATUS_EQUAL(Status::kWouldBlock, b.receive(got));  // taken once only
  LONGS_EQUAL(1, a.counters().frames_sent);
  LONGS_EQUAL(0, a.counters().frames_received);
  LONGS_EQUAL(1, b.counters().frames_received);
}

TEST(MemoryBus, StampsFramesWithTheInjectedBusTime) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach();
  Frame f = frame(0x80, 0, 0);
  f.timestamp_us = 999999;  // ignored on sending
  bus.set_time_us(1000);
  STATUS_EQUAL(Status::kOk, a.send(f));
  bus.set_time_us(2500);
  STATUS_EQUAL(Status::kOk, a.send(f));
  bus.set_time_us(2000);  // never goes back
  LONGS_EQUAL(2500, bus.time_us());
  Frame got;
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(1000, got.timestamp_us);
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(2500, got.timestamp_us);
}

TEST(MemoryBus, KeepsSendingOrderAcrossSenders) {
  MemoryBus bus(16);
  auto& a = bus.attach();
  auto& b = bus.attach();
  auto& r = bus.attach();
  for (std::uint8_t i = 0; i < 6; ++i) {
    STATUS_EQUAL(Status::kOk, (i % 2 == 0 ? a : b).send(frame(0x100U + i, i)));
  }
  Frame got;
  for (std::uint8_t i = 0; i < 6; ++i) {
    STATUS_EQUAL(Status::kOk, r.receive(got));
    LONGS_EQUAL(0x100 + i, got.id);
    LONGS_EQUAL(i, got.data[0]);
  }
  // a saw b's three frames, b saw a's three.
  LONGS_EQUAL(3, a.pending());
  LONGS_EQUAL(3, b.pending());
}

TEST(MemoryBus, RefusesInvalidFramesAndCountsThem) {
  MemoryBus bus(4);
  auto& a = bus.attach();
  auto& b = bus.attach();
  Frame f = frame(0x800);  // 12 bits in a standard id
  STATUS_EQUAL(Status::kInvalidArgument, a.send(f));
  f = frame(0x123);
  f.dlc = 9;
  STATUS_EQUAL(Status::kInvalidArgument, a.send(f));
  f = frame(0x20000000);
  f.extended = true;
  STATUS_EQUAL(Status::kInvalidArgument, a.send(f));
  f.id = 0x1FFFFFFF;
  STATUS_EQUAL(Status::kOk, a.send(f));
  LONGS_EQUAL(3, a.counters().malformed);
  LONGS_EQUAL(1, a.counters().frames_sent);
  LONGS_EQUAL(1, b.pending());
}

TEST(MemoryBus, DropsTheNthMatchingFrameOnly) {
  MemoryBus bus(16);
  auto& a = bus.attach();
  auto& b = bus.attach();
  FaultRule r;
  r.id = 0x080;
  r.mask = 0x7FF;
  r.action = FaultAction::kDrop;
  r.first = 3;
  r.count = 1;
  STATUS_EQUAL(Status::kOk, bus.add_fault(r));
  for (std::uint8_t i = 1; i <= 5; ++i) {
    STATUS_EQUAL(Status::kOk, a.send(frame(0x080, i)));
    STATUS_EQUAL(Status::kOk, a.send(frame(0x181, i)));  // never matches
  }
  Frame got;
  const std::uint8_t expected_sync[] = {1, 2, 4, 5};
  std::size_t k = 0;
  std::size_t tpdo = 0;
  while (b.receive(got) == Status::kOk) {
    if (got.id == 0x080) {
      CHECK(k < 4);
      LONGS_EQUAL(expected_sync[k++], got.data[0]);
    } else {
      ++tpdo;
    }
  }
  LONGS_EQUAL(4, k);
  LONGS_EQUAL(5, tpdo);
  LONGS_EQUAL(1, bus.fault_counters().dropped);
  LONGS_EQUAL(10, a.counters().frames_sent);  // a dropped frame was still sent
}

TEST(MemoryBus, DropsTheNextKFramesMatchingAMask) {
  MemoryBus bus(16);
  auto& a = bus.attach();
  auto& b = bus.attach();
  FaultRule r;
  r.id = 0x180;
  r.mask = 0x780;  // 0x180..0x1FF: every TPDO1
  r.count = 2;
  STATUS_EQUAL(Status::kOk, bus.add_fault(r));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x181, 1)));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x700, 2)));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x183, 3)));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x182, 4)));
  Frame got;
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0x700, got.id);
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0x182, got.id);
  STATUS_EQUAL(Status::kWouldBlock, b.receive(got));
}

TEST(MemoryBus, RuleMatchesOnlyItsFormat) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach();
  FaultRule r;  // mask 0: every id
  r.format = FrameFormat::kExtended;
  STATUS_EQUAL(Status::kOk, bus.add_fault(r));
  Frame ext = frame(0x181);
  ext.extended = true;
  STATUS_EQUAL(Status::kOk, a.send(ext));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x181)));
  Frame got;
  STATUS_EQUAL(Status::kOk, b.receive(got));
  CHECK_FALSE(got.extended);
  STATUS_EQUAL(Status::kWouldBlock, b.receive(got));
}

TEST(MemoryBus, DelaysAFrameUntilTheBusTimeReachesIt) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach();
  FaultRule r;
  r.id = 0x201;
  r.mask = 0x7FF;
  r.action = FaultAction::kDelay;
  r.delay_us = 300;
  r.count = 1;
  STATUS_EQUAL(Status::kOk, bus.add_fault(r));
  bus.set_time_us(1000);
  STATUS_EQUAL(Status::kOk, a.send(frame(0x201, 1)));  // due at 1300
  STATUS_EQUAL(Status::kOk, a.send(frame(0x202, 2)));  // not delayed
  LONGS_EQUAL(1, bus.in_flight());
  Frame got;
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0x202, got.id);  // overtaken
  STATUS_EQUAL(Status::kWouldBlock, b.receive(got));
  bus.set_time_us(1299);
  STATUS_EQUAL(Status::kWouldBlock, b.receive(got));
  bus.set_time_us(1300);
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0x201, got.id);
  LONGS_EQUAL(1300, got.timestamp_us);
  LONGS_EQUAL(0, bus.in_flight());
  LONGS_EQUAL(1, bus.fault_counters().delayed);
  STATUS_EQUAL(Status::kWouldBlock, a.receive(got));  // still no loopback
}

TEST(MemoryBus, DelayedFramesArriveInOrderOfDueTimeEvenAfterALargeStep) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach();
  FaultRule slow;
  slow.id = 0x001;
  slow.mask = 0x7FF;
  slow.action = FaultAction::kDelay;
  slow.delay_us = 500;
  FaultRule fast = slow;
  fast.id = 0x002;
  fast.delay_us = 100;
  STATUS_EQUAL(Status::kOk, bus.add_fault(slow));
  STATUS_EQUAL(Status::kOk, bus.add_fault(fast));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x001)));  // due 500
  STATUS_EQUAL(Status::kOk, a.send(frame(0x002)));  // due 100
  bus.set_time_us(10000);
  Frame got;
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0x002, got.id);
  LONGS_EQUAL(100, got.timestamp_us);
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0x001, got.id);
  LONGS_EQUAL(500, got.timestamp_us);
}

TEST(MemoryBus, FullInFlightQueueRefusesTheDelayedFrame) {
  MemoryBus bus(8, 2);
  auto& a = bus.attach();
  bus.attach();
  FaultRule r;
  r.action = FaultAction::kDelay;
  r.delay_us = 10;
  STATUS_EQUAL(Status::kOk, bus.add_fault(r));
  STATUS_EQUAL(Status::kOk, a.send(frame(1)));
  STATUS_EQUAL(Status::kOk, a.send(frame(2)));
  STATUS_EQUAL(Status::kWouldBlock, a.send(frame(3)));
  LONGS_EQUAL(1, a.counters().tx_queue_full);
  LONGS_EQUAL(2, a.counters().frames_sent);
  LONGS_EQUAL(1, bus.fault_counters().in_flight_full);
}

TEST(MemoryBus, CorruptsDataBits) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach();
  FaultRule r;
  r.action = FaultAction::kCorruptData;
  r.data_xor[1] = 0x0F;
  r.count = 1;
  STATUS_EQUAL(Status::kOk, bus.add_fault(r));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x181, 0x11)));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x181, 0x11)));
  Frame got;
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0x11, got.data[0]);
  LONGS_EQUAL(0xAA, got.data[1]);  // 0xA5 ^ 0x0F
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0xA5, got.data[1]);  // rule used up
  LONGS_EQUAL(1, bus.fault_counters().corrupted);
}

TEST(MemoryBus, CorruptsTheDlc) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach();
  FaultRule shorter;
  shorter.action = FaultAction::kCorruptDlc;
  shorter.bad_dlc = 1;
  shorter.count = 1;
  STATUS_EQUAL(Status::kOk, bus.add_fault(shorter));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x181, 0x11)));
  Frame got;
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(1, got.dlc);
  LONGS_EQUAL(0x11, got.data[0]);
  LONGS_EQUAL(0, got.data[1]);

  bus.clear_faults();
  FaultRule invalid;
  invalid.action = FaultAction::kCorruptDlc;
  invalid.bad_dlc = 12;
  STATUS_EQUAL(Status::kOk, bus.add_fault(invalid));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x181)));
  STATUS_EQUAL(Status::kWouldBlock, b.receive(got));  // dlc 12: not a classic frame
  LONGS_EQUAL(1, b.counters().malformed);
}

TEST(MemoryBus, RejectsBadRulesAndTooManyRules) {
  MemoryBus bus(4, 0, 2);
  FaultRule r;
  r.first = 0;
  STATUS_EQUAL(Status::kInvalidArgument, bus.add_fault(r));
  r.first = 1;
  r.bad_dlc = 16;
  STATUS_EQUAL(Status::kInvalidArgument, bus.add_fault(r));
  r.bad_dlc = 15;
  STATUS_EQUAL(Status::kOk, bus.add_fault(r));
  STATUS_EQUAL(Status::kOk, bus.add_fault(r));
  STATUS_EQUAL(Status::kCapacityExceeded, bus.add_fault(r));
}

TEST(MemoryBus, BusOffRefusesSendingAndReceiving) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach();
  auto& c = bus.attach();
  bus.force_bus_off(b, true);
  CHECK(b.error_state() == ErrorState::kBusOff);
  CHECK(a.error_state() == ErrorState::kErrorActive);
  STATUS_EQUAL(Status::kBusOff, b.send(frame(0x181)));
  STATUS_EQUAL(Status::kOk, a.send(frame(0x182)));
  LONGS_EQUAL(0, b.pending());  // off the bus
  LONGS_EQUAL(1, c.pending());
  LONGS_EQUAL(1, b.counters().error_frames);

  bus.force_bus_off(true);
  STATUS_EQUAL(Status::kBusOff, a.send(frame(0x183)));
  STATUS_EQUAL(Status::kBusOff, c.send(frame(0x183)));
  CHECK(c.error_state() == ErrorState::kBusOff);

  bus.force_bus_off(false);
  CHECK(b.error_state() == ErrorState::kErrorActive);
  STATUS_EQUAL(Status::kOk, b.send(frame(0x184)));
  LONGS_EQUAL(1, a.pending());

  bus.force_error_state(a, ErrorState::kErrorPassive);
  CHECK(a.error_state() == ErrorState::kErrorPassive);
  STATUS_EQUAL(Status::kOk, a.send(frame(0x185)));  // error-passive still sends
}

TEST(MemoryBus, OverflowingReceiveQueueDropsAndCounts) {
  MemoryBus bus(3);
  auto& a = bus.attach();
  auto& b = bus.attach();
  auto& big = bus.attach(10);
  for (std::uint8_t i = 0; i < 5; ++i) {
    STATUS_EQUAL(Status::kOk, a.send(frame(0x100U + i, i)));
  }
  LONGS_EQUAL(3, b.pending());
  LONGS_EQUAL(2, b.counters().rx_dropped);
  LONGS_EQUAL(0, big.counters().rx_dropped);
  LONGS_EQUAL(5, big.pending());
  Frame got;
  STATUS_EQUAL(Status::kOk, b.receive(got));
  LONGS_EQUAL(0x100, got.id);  // the oldest are kept, the newest lost
}

TEST(MemoryBus, CountsBitsOnTheWire) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach();
  Frame sync;
  sync.id = 0x080;
  STATUS_EQUAL(Status::kOk, a.send(sync));  // 51 bits (hand-checked in test_can_frame)
  Frame zeros;
  zeros.id = 0;
  zeros.dlc = 8;
  STATUS_EQUAL(Status::kOk, b.send(zeros));  // 127 bits
  LONGS_EQUAL(51, a.counters().bits_sent);
  LONGS_EQUAL(127, b.counters().bits_sent);
  LONGS_EQUAL(178, bus.bits_on_bus());
  STATUS_EQUAL(Status::kBusOff, (bus.force_bus_off(a, true), a.send(sync)));
  LONGS_EQUAL(51, a.counters().bits_sent);  // refused frames put no bits on the bus
}

TEST(MemoryBus, HoldsEverythingInsideAndRefusesAnEndpointBeyondItsLimit) {
  // No heap: the endpoints and their queues are part of the bus object.
  MemoryBus bus(4);
  std::array<MemoryBus::Endpoint*, robotenis::can::kMaxEndpoints> ends{};
  for (auto& e : ends) e = &bus.attach();
  LONGS_EQUAL(robotenis::can::kMaxEndpoints, bus.endpoint_count());
  LONGS_EQUAL(0, bus.attach_refused());
  // One more: a detached endpoint, bus-off for good, counted.
  MemoryBus::Endpoint& extra = bus.attach();
  LONGS_EQUAL(1, bus.attach_refused());
  LONGS_EQUAL(robotenis::can::kMaxEndpoints, bus.endpoint_count());
  CHECK(extra.error_state() == ErrorState::kBusOff);
  STATUS_EQUAL(Status::kBusOff, extra.send(frame(0x123)));
  bus.force_bus_off(extra, false);  // not the bus's: stays off
  CHECK(extra.error_state() == ErrorState::kBusOff);
  // The others still talk, and the extra endpoint hears nothing.
  STATUS_EQUAL(Status::kOk, ends[0]->send(frame(0x124)));
  for (std::size_t i = 1; i < ends.size(); ++i) LONGS_EQUAL(1, ends[i]->pending());
  LONGS_EQUAL(0, extra.pending());
}

TEST(MemoryBus, ReceiveQueueLargerThanTheLimitIsCutToIt) {
  MemoryBus bus(8);
  auto& a = bus.attach();
  auto& b = bus.attach(robotenis::can::kMaxRxFrames + 100);
  for (std::size_t i = 0; i < robotenis::can::kMaxRxFrames + 10; ++i) {
    STATUS_EQUAL(Status::kOk, a.send(frame(0x100)));
  }
  LONGS_EQUAL(robotenis::can::kMaxRxFrames, b.pending());
  LONGS_EQUAL(10, b.counters().rx_dropped);
}
