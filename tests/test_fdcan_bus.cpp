// The FDCAN backend's register side (platform/mcu/can/fdcan_bus.*) on the
// host, against memory standing in for FDCAN1's registers and the message
// RAM: what open() writes where (RM0433's offsets: NBTP 0x01C, SIDFC 0x084,
// GFC 0x080, RXF0C 0x0A0, TXBC 0x0C0, CCCR 0x018; the filters from word 0),
// which element send() fills for the Tx FIFO's put index (TXFQS.TFQPI) and
// which TXBAR bit it sets, which element receive() reads for the get index
// (RXF0S.F0GI) and what it acknowledges (RXF0A), and the bus-off sequence
// (PSR.BO with CCCR.INIT set by the core; INIT cleared after the hold-off).
// The memory holds what is written and nothing more: the hardware's own
// reactions (indices moving, flags clearing) are the test's to play.
#include <array>
#include <cstdint>

#include <CppUTest/TestHarness.h>

#include "can/fdcan_bus.hpp"
#include "can/fdcan_regs.hpp"
#include "drivers/canopen/codec.hpp"

namespace fdcan = robotenis::mcu::fdcan;
using robotenis::Status;
using robotenis::can::ErrorState;
using robotenis::can::Frame;
using robotenis::mcu::FdcanBus;

namespace {

std::uint64_t g_now_us = 0;
std::uint64_t now_us() { return g_now_us; }

constexpr std::array<std::uint8_t, 3> kNodes{1, 2, 3};
const auto kFilters = robotenis::canopen::master_receive_filters(kNodes);

struct FakeFdcan {
  std::array<std::uint32_t, 0x100> regs{};  // 0x000..0x3FF
  std::array<std::uint32_t, fdcan::kMessageRamWords> ram{};
  FdcanBus bus{reinterpret_cast<std::uintptr_t>(regs.data()), 0, &now_us, reinterpret_cast<std::uintptr_t>(ram.data())};

  FakeFdcan() { reg(fdcan::kEndn) = fdcan::kEndiannessValue; }
  std::uint32_t& reg(std::uintptr_t offset) { return regs[offset / 4]; }

  robotenis::Result<void> open(std::uint32_t kernel_hz = 80'000'000) {
    FdcanBus::Config c;
    c.kernel_hz = kernel_hz;
    c.filters = kFilters.data();
    c.filter_count = kFilters.size();
    auto r = bus.open(c);
    UNSIGNED_LONGS_EQUAL(0x3FFFFFFF, reg(fdcan::kIr));  // every flag written with 1: cleared
    reg(fdcan::kIr) = 0;                                // as the hardware then reads it
    return r;
  }
};

Frame frame(std::uint32_t id, std::initializer_list<std::uint8_t> data) {
  Frame f;
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(data.size());
  std::size_t i = 0;
  for (std::uint8_t b : data) f.data[i++] = b;
  return f;
}

}  // namespace

TEST_GROUP(FdcanBus){void setup() override{g_now_us = 0;
}
}
;

TEST(FdcanBus, OpenWritesTimingPlanFiltersAndLeavesInit) {
  FakeFdcan f;
  f.reg(fdcan::kCccr) = fdcan::kCccrInit | fdcan::kCccrFdoe;  // the reset state, and FD left on by someone
  CHECK_TRUE(f.open().ok());
  UNSIGNED_LONGS_EQUAL(0x02040C01, f.reg(fdcan::kNbtp));
  UNSIGNED_LONGS_EQUAL(0x000C0000, f.reg(fdcan::kSidfc));  // 12 filters from word 0
  UNSIGNED_LONGS_EQUAL(0, f.reg(fdcan::kXidfc));
  UNSIGNED_LONGS_EQUAL(0x00200030, f.reg(fdcan::kRxf0c));  // 32 elements from word 12
  UNSIGNED_LONGS_EQUAL(0x10000230, f.reg(fdcan::kTxbc));   // 16 elements from word 140, FIFO mode
  // GFC: ANFS 10 (bits 5:4), ANFE 10 (3:2), RRFS 1, RRFE 1.
  UNSIGNED_LONGS_EQUAL(0x2B, f.reg(fdcan::kGfc));
  // Classic CAN, running: INIT, CCE, FDOE and BRSE clear.
  UNSIGNED_LONGS_EQUAL(
      0, f.reg(fdcan::kCccr) & (fdcan::kCccrInit | fdcan::kCccrCce | fdcan::kCccrFdoe | fdcan::kCccrBrse));
  UNSIGNED_LONGS_EQUAL(0x898107FF, f.ram[0]);  // TPDO1 of node 1, as RM0433's S0 layout gives it
  for (std::size_t k = 0; k < kFilters.size(); ++k) {
    UNSIGNED_LONGS_EQUAL(kFilters[k].id, (f.ram[k] >> 16) & 0x7FF);
  }
  UNSIGNED_LONGS_EQUAL(0, f.ram[12]);  // the FIFOs' words start cleared
  CHECK_TRUE(f.bus.error_state() == ErrorState::kErrorActive);
}

TEST(FdcanBus, OpenRefusesAnAbsentInstanceAndWhatCannotBeConfigured) {
  FakeFdcan f;
  f.reg(fdcan::kEndn) = 0;  // no bus clock: the registers read zero
  FdcanBus::Config none;
  none.kernel_hz = 80'000'000;
  auto r = f.bus.open(none);
  CHECK_TRUE(r.status() == Status::kUnavailable);
  STRCMP_CONTAINS("no answer", r.error().what);
  UNSIGNED_LONGS_EQUAL(0, f.reg(fdcan::kNbtp));
  CHECK_TRUE(f.bus.error_state() == ErrorState::kBusOff);  // not on the bus
  CHECK_TRUE(f.bus.send(frame(0x080, {})) == Status::kBusOff);

  FakeFdcan g;
  FdcanBus::Config c;
  c.kernel_hz = 7'000'000;  // 7 clocks a bit at 1 Mbit/s
  r = g.bus.open(c);
  CHECK_TRUE(r.status() == Status::kUnreachable);
  UNSIGNED_LONGS_EQUAL(0, g.reg(fdcan::kCccr) & fdcan::kCccrInit);  // never put into INIT
}

TEST(FdcanBus, SendFillsThePutIndexElementAndRequestsIt) {
  FakeFdcan f;
  CHECK_TRUE(f.open().ok());
  f.reg(fdcan::kTxfqs) = 5U << 16;  // TFQPI = 5
  CHECK_TRUE(f.bus.send(frame(0x201, {1, 2, 3, 4, 5, 6, 7, 8})) == Status::kOk);
  const std::size_t e = 140 + 5 * 4;
  UNSIGNED_LONGS_EQUAL(0x08040000, f.ram[e]);
  UNSIGNED_LONGS_EQUAL(0x00080000, f.ram[e + 1]);
  UNSIGNED_LONGS_EQUAL(0x04030201, f.ram[e + 2]);
  UNSIGNED_LONGS_EQUAL(0x08070605, f.ram[e + 3]);
  UNSIGNED_LONGS_EQUAL(1U << 5, f.reg(fdcan::kTxbar));
  UNSIGNED_LONGS_EQUAL(1, f.bus.counters().frames_sent);

  f.reg(fdcan::kTxbar) = 0;
  f.reg(fdcan::kTxfqs) = (1U << 21) | (6U << 16);  // TFQF: full
  CHECK_TRUE(f.bus.send(frame(0x080, {})) == Status::kWouldBlock);
  UNSIGNED_LONGS_EQUAL(0, f.reg(fdcan::kTxbar));
  UNSIGNED_LONGS_EQUAL(1, f.bus.counters().tx_queue_full);

  f.reg(fdcan::kTxfqs) = 0;
  Frame bad = frame(0x080, {});
  bad.dlc = 9;
  CHECK_TRUE(f.bus.send(bad) == Status::kInvalidArgument);
  UNSIGNED_LONGS_EQUAL(1, f.bus.counters().malformed);
  UNSIGNED_LONGS_EQUAL(0, f.reg(fdcan::kTxbar));
}

TEST(FdcanBus, ReceiveReadsTheGetIndexElementAndAcknowledgesIt) {
  FakeFdcan f;
  CHECK_TRUE(f.open().ok());
  Frame out;
  CHECK_TRUE(f.bus.receive(out) == Status::kWouldBlock);  // F0FL = 0
  const std::size_t e = 12 + 3 * 4;                       // element 3 of Rx FIFO 0
  f.ram[e] = 0x182U << 18;                                // TPDO1 of node 2
  f.ram[e + 1] = 6U << 16;
  f.ram[e + 2] = 0x44332211;
  f.ram[e + 3] = 0x00006655;
  f.reg(fdcan::kRxf0s) = (3U << 8) | 1U;  // F0GI 3, F0FL 1
  f.reg(fdcan::kIr) = fdcan::kIrRf0l;     // and a frame was lost before
  g_now_us = 4'000;
  CHECK_TRUE(f.bus.receive(out) == Status::kOk);
  UNSIGNED_LONGS_EQUAL(0x182, out.id);
  UNSIGNED_LONGS_EQUAL(6, out.dlc);
  UNSIGNED_LONGS_EQUAL(0x66, out.data[5]);
  UNSIGNED_LONGS_EQUAL(4'000, out.timestamp_us);
  UNSIGNED_LONGS_EQUAL(3, f.reg(fdcan::kRxf0a));
  UNSIGNED_LONGS_EQUAL(1, f.bus.counters().frames_received);
  UNSIGNED_LONGS_EQUAL(1, f.bus.counters().rx_dropped);
}

TEST(FdcanBus, BusOffIsReportedAndRecoveredAfterTheHoldOff) {
  FakeFdcan f;
  CHECK_TRUE(f.open().ok());
  // The core goes bus-off: PSR.BO, and it sets CCCR.INIT itself.
  f.reg(fdcan::kPsr) = fdcan::kPsrBusOff;
  f.reg(fdcan::kCccr) = fdcan::kCccrInit;
  CHECK_TRUE(f.bus.error_state() == ErrorState::kBusOff);
  CHECK_TRUE(f.bus.send(frame(0x080, {})) == Status::kBusOff);
  Frame out;
  g_now_us = 10'000;
  CHECK_TRUE(f.bus.receive(out) == Status::kWouldBlock);
  UNSIGNED_LONGS_EQUAL(1, f.bus.bus_off_events());
  g_now_us = 109'999;
  CHECK_TRUE(f.bus.receive(out) == Status::kWouldBlock);
  CHECK_TRUE((f.reg(fdcan::kCccr) & fdcan::kCccrInit) != 0);  // still held off
  g_now_us = 110'000;
  CHECK_TRUE(f.bus.receive(out) == Status::kWouldBlock);
  CHECK_TRUE((f.reg(fdcan::kCccr) & fdcan::kCccrInit) == 0);  // cleared: the recovery sequence runs
  // The core rejoins after 128 x 11 recessive bits: BO clears, sending works again.
  f.reg(fdcan::kPsr) = 0;
  CHECK_TRUE(f.bus.error_state() == ErrorState::kErrorActive);
  CHECK_TRUE(f.bus.send(frame(0x080, {})) == Status::kOk);
  f.reg(fdcan::kPsr) = fdcan::kPsrErrorPassive;
  CHECK_TRUE(f.bus.error_state() == ErrorState::kErrorPassive);
}
