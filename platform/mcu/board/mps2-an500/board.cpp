// Board support of QEMU's mps2-an500 (an MPS2 board with the AN500 image: a
// Cortex-M7 with a double-precision FPU at 25 MHz): the vector table, the
// console on UART0, the clock on CMSDK timer 1, the tick on CMSDK timer 0 and
// the end of the run through semihosting.
#include <cstddef>
#include <cstdint>
#include <initializer_list>

#include "board/mps2-an500/cmsdk_timer_regs.hpp"
#include "board/mps2-an500/cmsdk_uart_regs.hpp"
#include "board/mps2-an500/mps2_an500_map.hpp"
#include "common/armv7m_regs.hpp"
#include "common/board.hpp"
#include "common/console.hpp"
#include "common/mmio.hpp"
#include "common/runtime.hpp"
#include "common/semihosting.hpp"
#include "common/vector_table.hpp"

extern "C" {
extern std::uint32_t _stack_top[];
void Reset_Handler();
void Fault_Handler();
void Unexpected_Handler();
void Timer0_Handler();
void PendSV_Handler();
void Uart1Rx_Handler();
void Uart1Tx_Handler();
}

namespace robotenis::mcu {
namespace {

namespace map = mps2_an500;
constexpr std::uint64_t kNsPerSecond = 1'000'000'000;
constexpr std::uint64_t kClockPeriod_ns = kNsPerSecond / map::kSystemClock_Hz;  // 40 ns
constexpr std::uint64_t kCounterWrap = std::uint64_t{1} << 32;

TickHandler g_tick_handler = nullptr;

}  // namespace

void board_put_byte(char byte) {
  const Address base = map::kUart0Base;
  while ((read32(base + cmsdk_uart::kState) & cmsdk_uart::kStateTxFull) != 0) {
  }
  write32(base + cmsdk_uart::kData, static_cast<std::uint8_t>(byte));
}

void board_init() {
  const Address base = map::kUart0Base;
  write32(base + cmsdk_uart::kBaudDiv, cmsdk_uart::kMinBaudDiv);
  write32(base + cmsdk_uart::kCtrl, cmsdk_uart::kCtrlTxEnable | cmsdk_uart::kCtrlRxEnable);
  console_init(&board_put_byte);
  board_clock_start();
}

void board_exit(std::uint32_t status) { semihosting::exit(status); }

void board_clock_start() {
  const Address base = map::kTimer1Base;
  write32(base + cmsdk_timer::kCtrl, 0);
  write32(base + cmsdk_timer::kReload, cmsdk_timer::kMaxReload);
  write32(base + cmsdk_timer::kValue, cmsdk_timer::kMaxReload);
  write32(base + cmsdk_timer::kCtrl, cmsdk_timer::kCtrlEnable);
}

std::uint64_t board_clock_resolution_ns() { return kClockPeriod_ns; }

// The timer counts down from 2^32 - 1: the counts elapsed are its complement.
// A reading below the previous one is a wrap.
std::uint64_t BoardClock::DoNowNs() const {
  const std::uint32_t count = ~read32(map::kTimer1Base + cmsdk_timer::kValue);
  if (count < last_count_) {
    high_ += kCounterWrap;
  }
  last_count_ = count;
  return (high_ + count) * kClockPeriod_ns;
}

// The tick is CMSDK timer 0, reloading every period: a peripheral interrupt,
// as a real board's hardware timer is. Under QEMU 7.2 with -icount
// sleep=off, a core idle in WFI is woken one period late (SysTick or this
// timer alike): the tick intervals then read twice the period, although the
// instructions counted in a tick are exact. A busy idle loop reads the period.
bool board_tick_start(std::uint64_t period_ns, TickHandler handler) {
  const std::uint64_t counts = period_ns / kClockPeriod_ns;
  if (counts == 0 || counts - 1 > cmsdk_timer::kMaxReload || handler == nullptr) {
    return false;
  }
  g_tick_handler = handler;
  const Address base = map::kTimer0Base;
  write32(base + cmsdk_timer::kCtrl, 0);
  write32(base + cmsdk_timer::kReload, static_cast<std::uint32_t>(counts - 1));
  write32(base + cmsdk_timer::kValue, static_cast<std::uint32_t>(counts - 1));
  write32(base + cmsdk_timer::kIntStatus, cmsdk_timer::kIntPending);
  armv7m::nvic_enable(map::kIrqTimer0);
  write32(base + cmsdk_timer::kCtrl, cmsdk_timer::kCtrlEnable | cmsdk_timer::kCtrlInterruptEnable);
  return true;
}

void board_tick_stop() {
  write32(map::kTimer0Base + cmsdk_timer::kCtrl, 0);
  armv7m::nvic_disable(map::kIrqTimer0);
}

void board_tick_on_trigger(TickHandler handler) {
  g_tick_handler = handler;
  write32(armv7m::kScbShpr3, (read32(armv7m::kScbShpr3) & ~(armv7m::kLowestPriority << armv7m::kShpr3PendSvShift)) |
                                 (armv7m::kTickPriority << armv7m::kShpr3PendSvShift));
}

void board_tick_trigger() { write32(armv7m::kScbIcsr, armv7m::kIcsrPendSvSet); }

}  // namespace robotenis::mcu

extern "C" void PendSV_Handler() {
  if (robotenis::mcu::g_tick_handler != nullptr) {
    robotenis::mcu::g_tick_handler();
  }
}

// UART1 carries the SLCAN link when an image uses it; otherwise its
// interrupts are unexpected.
extern "C" __attribute__((weak)) void Uart1Rx_Handler() { Unexpected_Handler(); }
extern "C" __attribute__((weak)) void Uart1Tx_Handler() { Unexpected_Handler(); }

extern "C" void Timer0_Handler() {
  using namespace robotenis::mcu;
  write32(mps2_an500::kTimer0Base + cmsdk_timer::kIntStatus, cmsdk_timer::kIntPending);
  if (robotenis::mcu::g_tick_handler != nullptr) {
    robotenis::mcu::g_tick_handler();
  }
}

// The vector table (common/vector_table.hpp), with this board's interrupts.
namespace {
constexpr auto make_board_vector_table() {
  auto t = robotenis::mcu::make_vector_table<robotenis::mcu::mps2_an500::kIrqCount>(
      _stack_top, &Reset_Handler, &Fault_Handler, &PendSV_Handler, &Unexpected_Handler);
  robotenis::mcu::set_irq(t, robotenis::mcu::mps2_an500::kIrqTimer0, &Timer0_Handler);
  robotenis::mcu::set_irq(t, robotenis::mcu::mps2_an500::kIrqUart1Rx, &Uart1Rx_Handler);
  robotenis::mcu::set_irq(t, robotenis::mcu::mps2_an500::kIrqUart1Tx, &Uart1Tx_Handler);
  return t;
}
}  // namespace

__attribute__((section(".isr_vector"), used)) const auto g_vector_table = make_board_vector_table();
