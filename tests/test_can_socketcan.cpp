// The SocketCAN backend on a real kernel: run inside the test VM (run_vm.sh),
// where vcan0 is up with a CAN FD MTU and can-utils' cansend is in /bin. It
// needs a kernel with CAN, so it is not a host test (CTest: socketcan_vm).
#include <time.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <utility>

#include "drivers/can/can_frame.hpp"
#include "drivers/can/socketcan_bus.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::Result;
using robotenis::Status;
using robotenis::can::ErrorState;
using robotenis::can::Frame;
using robotenis::can::SocketCanBus;

namespace {

#define STATUS_EQUAL(expected, actual) LONGS_EQUAL(static_cast<int>(expected), static_cast<int>(actual))

std::unique_ptr<SocketCanBus> open_or_fail(const char* iface, const SocketCanBus::Filter* filters = nullptr,
                                           std::size_t n = 0) {
  Result<std::unique_ptr<SocketCanBus>> bus = SocketCanBus::open(iface, filters, n);
  if (!bus.ok()) {
    FAIL(bus.error().context.data());
  }
  return std::move(bus.value());
}

// The one-line message of a failed open(), printed for the test log.
const char* message_of(const Result<std::unique_ptr<SocketCanBus>>& r) {
  std::printf("  (message: %s)\n", r.error().context.data());
  return r.error().context.data();
}

std::uint64_t now_us() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::uint64_t>(t.tv_sec) * 1000000U + static_cast<std::uint64_t>(t.tv_nsec) / 1000U;
}

// Another sender on the bus: can-utils' cansend, a program independent of this code.
void cansend(const char* frame) {
  char cmd[160];
  (void)std::snprintf(cmd, sizeof cmd, "cansend vcan0 %s", frame);  // frames are short literals
  const int rc = std::system(cmd);
  if (rc != 0) {
    char msg[400];
    (void)std::snprintf(msg, sizeof msg, "'%s' failed (%d): is can-utils' cansend in the VM (run_vm.sh --prog)?", cmd,
                        rc);
    FAIL(msg);
  }
}

// Reads until a frame arrives or the timeout passes; error frames are consumed on the way.
Status receive_within(SocketCanBus& bus, Frame& out, std::int64_t timeout_us = 500000) {
  const std::uint64_t end = now_us() + static_cast<std::uint64_t>(timeout_us);
  for (;;) {
    const Status s = bus.receive(out);
    if (s != Status::kWouldBlock || now_us() > end) {
      return s;
    }
    (void)bus.wait_readable(10000);
  }
}

// Lets the kernel deliver what was sent, then reads everything pending.
void drain(SocketCanBus& bus) {
  Frame f;
  while (bus.wait_readable(20000) == Status::kOk && bus.receive(f) != Status::kIoError) {
  }
}

Frame make(std::uint32_t id, std::initializer_list<std::uint8_t> data, bool extended = false) {
  Frame f;
  f.id = id;
  f.extended = extended;
  f.dlc = static_cast<std::uint8_t>(data.size());
  std::size_t i = 0;
  for (std::uint8_t b : data) {
    f.data[i++] = b;
  }
  return f;
}

}  // namespace

TEST_GROUP(SocketCanOpen){};

TEST(SocketCanOpen, MissingInterfaceIsUnavailableAndNamed) {
  const auto bus = SocketCanBus::open("vcan9");
  STATUS_EQUAL(Status::kUnavailable, bus.status());
  CHECK(bus.value() == nullptr);
  // The interface, the step and the system's reason (ENODEV).
  STRCMP_EQUAL("CAN interface 'vcan9': not found (No such device)", message_of(bus));
}

TEST(SocketCanOpen, BadNamesAndFiltersAreInvalidArguments) {
  const auto empty = SocketCanBus::open("");
  STATUS_EQUAL(Status::kInvalidArgument, empty.status());
  STRCMP_EQUAL("CAN interface '': empty interface name", message_of(empty));
  const auto long_name = SocketCanBus::open("a_name_too_long_for_linux");
  STATUS_EQUAL(Status::kInvalidArgument, long_name.status());
  STRCMP_EQUAL("CAN interface 'a_name_too_long_for_linux': interface name longer than 15 characters",
               message_of(long_name));
  const SocketCanBus::Filter wide{0x800, 0x7FF, false};  // 12 bits in a standard filter
  const auto filtered = SocketCanBus::open("vcan0", &wide, 1);
  STATUS_EQUAL(Status::kInvalidArgument, filtered.status());
  STRCMP_CONTAINS("beyond the identifier width", message_of(filtered));
  CHECK(filtered.value() == nullptr);
}

TEST(SocketCanOpen, NonCanInterfaceIsUnavailable) {
  const auto bus = SocketCanBus::open("lo");
  STATUS_EQUAL(Status::kUnavailable, bus.status());
  STRCMP_EQUAL("CAN interface 'lo': not a CAN interface", message_of(bus));
}

TEST(SocketCanOpen, InterfaceThatIsDownIsUnavailable) {
  LONGS_EQUAL(0, std::system("ip link add dev vcan1 type vcan"));
  const auto bus = SocketCanBus::open("vcan1");
  (void)std::system("ip link del dev vcan1");
  STATUS_EQUAL(Status::kUnavailable, bus.status());
  STRCMP_EQUAL("CAN interface 'vcan1': interface is down", message_of(bus));
}

TEST_GROUP(SocketCan){};

TEST(SocketCan, EmptySocketWouldBlock) {
  auto bus = open_or_fail("vcan0");
  Frame f;
  STATUS_EQUAL(Status::kWouldBlock, bus->receive(f));
  STATUS_EQUAL(Status::kTimeout, bus->wait_readable(1000));
  CHECK(bus->error_state() == ErrorState::kErrorActive);
  CHECK(bus->fd() >= 0);
  STRCMP_EQUAL("vcan0", bus->interface_name());
}

TEST(SocketCan, TwoSocketsExchangeFramesWithoutLoopbackToTheSender) {
  auto a = open_or_fail("vcan0");
  auto b = open_or_fail("vcan0");
  const Frame data = make(0x123, {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88});
  const Frame ext = make(0x1ABCDE0F, {0xDE, 0xAD, 0xBE, 0xEF}, true);
  Frame remote = make(0x080, {});
  remote.remote = true;
  remote.dlc = 0;
  STATUS_EQUAL(Status::kOk, a->send(data));
  STATUS_EQUAL(Status::kOk, a->send(ext));
  STATUS_EQUAL(Status::kOk, a->send(remote));

  Frame got;
  STATUS_EQUAL(Status::kOk, receive_within(*b, got));
  LONGS_EQUAL(0x123, got.id);
  CHECK_FALSE(got.extended);
  CHECK_FALSE(got.remote);
  LONGS_EQUAL(8, got.dlc);
  MEMCMP_EQUAL(data.data.data(), got.data.data(), 8);
  STATUS_EQUAL(Status::kOk, receive_within(*b, got));
  LONGS_EQUAL(0x1ABCDE0F, got.id);
  CHECK(got.extended);
  LONGS_EQUAL(4, got.dlc);
  LONGS_EQUAL(0xEF, got.data[3]);
  STATUS_EQUAL(Status::kOk, receive_within(*b, got));
  LONGS_EQUAL(0x080, got.id);
  CHECK(got.remote);

  STATUS_EQUAL(Status::kWouldBlock, a->receive(got));  // not its own frames
  LONGS_EQUAL(3, a->counters().frames_sent);
  LONGS_EQUAL(3, b->counters().frames_received);
  // 112 and 105 bits: reference frames of test_can_frame.
  LONGS_EQUAL(112 + 105 + robotenis::can::frame_bits_on_wire(remote), a->counters().bits_sent);

  // Back the other way.
  STATUS_EQUAL(Status::kOk, b->send(make(0x7FF, {1})));
  STATUS_EQUAL(Status::kOk, receive_within(*a, got));
  LONGS_EQUAL(0x7FF, got.id);
}

TEST(SocketCan, SendRefusesInvalidFrames) {
  auto a = open_or_fail("vcan0");
  Frame f = make(0x800, {});
  STATUS_EQUAL(Status::kInvalidArgument, a->send(f));
  f = make(0x100, {});
  f.dlc = 9;
  STATUS_EQUAL(Status::kInvalidArgument, a->send(f));
  LONGS_EQUAL(2, a->counters().malformed);
  LONGS_EQUAL(0, a->counters().frames_sent);
}

TEST(SocketCan, ReceiveFiltersPassOnlyMatchingIds) {
  auto a = open_or_fail("vcan0");
  const SocketCanBus::Filter filters[] = {{0x180, 0x780, false}, {0x700, 0x7FF, false}};
  auto b = open_or_fail("vcan0", filters, 2);
  STATUS_EQUAL(Status::kOk, a->send(make(0x181, {1})));
  STATUS_EQUAL(Status::kOk, a->send(make(0x201, {2})));        // filtered out
  STATUS_EQUAL(Status::kOk, a->send(make(0x181, {3}, true)));  // extended: filtered out
  STATUS_EQUAL(Status::kOk, a->send(make(0x1FF, {4})));
  STATUS_EQUAL(Status::kOk, a->send(make(0x701, {5})));  // filtered out
  STATUS_EQUAL(Status::kOk, a->send(make(0x700, {6})));
  Frame got;
  const std::uint32_t expected[] = {0x181, 0x1FF, 0x700};
  const std::uint8_t payload[] = {1, 4, 6};
  for (std::size_t i = 0; i < 3; ++i) {
    STATUS_EQUAL(Status::kOk, receive_within(*b, got));
    LONGS_EQUAL(expected[i], got.id);
    LONGS_EQUAL(payload[i], got.data[0]);
    CHECK_FALSE(got.extended);
  }
  STATUS_EQUAL(Status::kTimeout, b->wait_readable(50000));
  STATUS_EQUAL(Status::kWouldBlock, b->receive(got));
}

TEST(SocketCan, KernelTimestampsArePresentAndMonotonic) {
  auto a = open_or_fail("vcan0");
  auto b = open_or_fail("vcan0");
  const std::uint64_t t0 = now_us();
  constexpr int kFrames = 5;
  constexpr std::uint64_t kGapUs = 2000;
  for (int i = 0; i < kFrames; ++i) {
    STATUS_EQUAL(Status::kOk, a->send(make(0x300, {static_cast<std::uint8_t>(i)})));
    usleep(kGapUs);
  }
  std::uint64_t stamps[kFrames];
  Frame got;
  for (int i = 0; i < kFrames; ++i) {
    STATUS_EQUAL(Status::kOk, receive_within(*b, got));
    LONGS_EQUAL(i, got.data[0]);
    stamps[i] = got.timestamp_us;
  }
  const std::uint64_t t1 = now_us();
  LONGS_EQUAL(0, b->stats().timestamps_missing);
  // On CLOCK_MONOTONIC, between the first send and the last read (a margin of
  // 1 ms for the conversion from the kernel's CLOCK_REALTIME stamp).
  CHECK(stamps[0] + 1000 >= t0);
  CHECK(stamps[kFrames - 1] <= t1 + 1000);
  for (int i = 1; i < kFrames; ++i) {
    CHECK(stamps[i] >= stamps[i - 1]);
  }
  // The sender slept at least kGapUs between frames, whatever the emulation speed.
  CHECK(stamps[kFrames - 1] - stamps[0] + 1000 >= (kFrames - 1) * kGapUs);
}

TEST(SocketCan, ErrorFramesDriveTheErrorState) {
  auto a = open_or_fail("vcan0");
  Frame got;
  // Controller problem: tx error-passive (CAN_ERR_CRTL, data[1] = CAN_ERR_CRTL_TX_PASSIVE).
  cansend("20000004#0020000000000000");
  STATUS_EQUAL(Status::kWouldBlock, receive_within(*a, got, 100000));  // never returned as a frame
  CHECK(a->error_state() == ErrorState::kErrorPassive);
  LONGS_EQUAL(1, a->counters().error_frames);
  STATUS_EQUAL(Status::kOk, a->send(make(0x181, {1})));  // error-passive still sends

  cansend("20000040#0000000000000000");  // CAN_ERR_BUSOFF
  STATUS_EQUAL(Status::kWouldBlock, receive_within(*a, got, 100000));
  CHECK(a->error_state() == ErrorState::kBusOff);
  STATUS_EQUAL(Status::kBusOff, a->send(make(0x181, {2})));

  cansend("20000100#0000000000000000");  // CAN_ERR_RESTARTED
  STATUS_EQUAL(Status::kWouldBlock, receive_within(*a, got, 100000));
  CHECK(a->error_state() == ErrorState::kErrorActive);
  STATUS_EQUAL(Status::kOk, a->send(make(0x181, {3})));
  LONGS_EQUAL(3, a->counters().error_frames);
  LONGS_EQUAL(0x100, a->stats().last_error_class);
  LONGS_EQUAL(0, a->counters().frames_received);
}

TEST(SocketCan, CanFdFramesAreCountedAsMalformedAndSkipped) {
  auto a = open_or_fail("vcan0");
  cansend("123##1AABBCCDD");  // a CAN FD frame (vcan0 has the CAN FD MTU)
  cansend("124#0102");        // then a classic one
  Frame got;
  STATUS_EQUAL(Status::kOk, receive_within(*a, got));
  LONGS_EQUAL(0x124, got.id);
  LONGS_EQUAL(2, got.dlc);
  LONGS_EQUAL(1, a->counters().malformed);
  LONGS_EQUAL(1, a->counters().frames_received);
}

TEST(SocketCan, ReceiveOverflowIsCounted) {
  auto a = open_or_fail("vcan0");
  SocketCanBus::Options small;
  small.receive_buffer_bytes = 4096;  // a handful of frames
  auto opened = SocketCanBus::open("vcan0", small);
  STATUS_EQUAL(Status::kOk, opened.status());
  std::unique_ptr<SocketCanBus> b = std::move(opened.value());
  std::uint64_t sent = 0;
  for (int i = 0; i < 300; ++i) {
    const Status s = a->send(make(0x400, {static_cast<std::uint8_t>(i)}));
    if (s == Status::kOk) {
      ++sent;
    } else {
      STATUS_EQUAL(Status::kWouldBlock, s);  // the sender's own buffer, briefly full
      usleep(1000);
    }
  }
  drain(*b);
  // The kernel reports drops with the next frame queued: send a marker.
  STATUS_EQUAL(Status::kOk, a->send(make(0x401, {})));
  ++sent;
  drain(*b);
  std::printf("  (sent %llu, received %llu, dropped %llu)\n", static_cast<unsigned long long>(sent),
              static_cast<unsigned long long>(b->counters().frames_received),
              static_cast<unsigned long long>(b->counters().rx_dropped));
  CHECK(b->counters().rx_dropped > 0);
  LONGS_EQUAL(sent, b->counters().frames_received + b->counters().rx_dropped);
}

TEST(SocketCan, BusOffRestartIsAskedAfterTheRecoveryTimeAndCounted) {
  SocketCanBus::Options o;
  o.bus_off_restart_us = 100000;  // 100 ms
  Result<std::unique_ptr<SocketCanBus>> opened = SocketCanBus::open("vcan0", o);
  CHECK(opened.ok());
  SocketCanBus& a = **opened;
  Frame got;
  cansend("20000040#0000000000000000");  // CAN_ERR_BUSOFF
  STATUS_EQUAL(Status::kWouldBlock, receive_within(a, got, 20000));
  CHECK(a.error_state() == ErrorState::kBusOff);
  LONGS_EQUAL(1, a.stats().bus_offs);
  LONGS_EQUAL(0, a.stats().restart_requests);  // not before the recovery time
  const std::uint64_t t0 = now_us();
  while (a.stats().restart_requests == 0 && now_us() - t0 < 1000000) {
    (void)a.receive(got);
    usleep(1000);
  }
  LONGS_EQUAL(1, a.stats().restart_requests);
  CHECK(now_us() - t0 >= 50000);  // the 100 ms, counted from the report (20 ms of it waited above)
  // vcan has no CAN controller: the kernel refuses the restart, which is counted with its reason.
  LONGS_EQUAL(1, a.stats().restart_failures);
  CHECK(a.stats().last_restart_errno != 0);
  CHECK(a.error_state() == ErrorState::kBusOff);
  // The restart report, as a real controller sends it once restarted: active again.
  cansend("20000100#0000000000000000");  // CAN_ERR_RESTARTED
  STATUS_EQUAL(Status::kWouldBlock, receive_within(a, got, 100000));
  CHECK(a.error_state() == ErrorState::kErrorActive);
  LONGS_EQUAL(1, a.stats().restarts);
  STATUS_EQUAL(Status::kOk, a.send(make(0x181, {1})));
}
