// Board support of the NUCLEO-H743ZI (STM32H743ZI: Cortex-M7 with a
// double-precision FPU, 480 MHz): the vector table, the caches, the clock
// tree (nucleo_h743zi.hpp), the console on USART3 (the ST-LINK's virtual COM
// port, PD8/PD9, 115200 8N1), the scheduler's clock on TIM2 (32 bits, 25 ns
// a count), the tick on TIM6's update interrupt, and the end of a run: the
// core stops with interrupts masked (there is no semihosting host on a board).
#include <cstddef>
#include <cstdint>
#include <initializer_list>

#include "board/nucleo-h743zi/nucleo_h743zi.hpp"
#include "board/nucleo-h743zi/stm32h743_regs.hpp"
#include "common/armv7m_regs.hpp"
#include "common/board.hpp"
#include "common/console.hpp"
#include "common/mmio.hpp"
#include "common/runtime.hpp"
#include "common/vector_table.hpp"

extern "C" {
extern std::uint32_t _stack_top[];
void Reset_Handler();
void Fault_Handler();
void Unexpected_Handler();
void Tim6Dac_Handler();
void PendSV_Handler();
void Fdcan1It0_Handler();
}

namespace robotenis::mcu {
namespace {

namespace h7 = stm32h743;
constexpr std::uint32_t kHseHz = 8'000'000;
constexpr std::uint32_t kConsoleBaud = 115'200;
// TIM2 after its prescaler: 25 ns a count from the PLL's 240 or 200 MHz,
// 125 ns from the HSI's 64 MHz (the clock tree did not come up).
constexpr std::uint32_t kClockCountHz = 40'000'000;
constexpr std::uint32_t kFallbackClockCountHz = 8'000'000;
constexpr std::uint64_t kNsPerSecond = 1'000'000'000;
constexpr std::uint32_t kTickCountHz = 1'000'000;  // TIM6 after its prescaler: 1 us a count
constexpr std::uint64_t kCounterWrap = std::uint64_t{1} << 32;
constexpr std::uint32_t kReadyPolls = 1'000'000;  // > 10 ms at 64 MHz: an oscillator or PLL that never starts
constexpr std::uint32_t kButtonPin = 13;

nucleo::Clocks g_clocks;
TickHandler g_tick_handler = nullptr;
std::uint64_t g_clock_period_ns = kNsPerSecond / kFallbackClockCountHz;

bool wait_set(Address reg, std::uint32_t mask, std::uint32_t value) {
  for (std::uint32_t i = 0; i < kReadyPolls; ++i) {
    if ((read32(reg) & mask) == value) {
      return true;
    }
  }
  return false;
}

void set_bits(Address reg, std::uint32_t bits) { write32(reg, read32(reg) | bits); }

// I-cache: invalidate all, then enable. D-cache: invalidate every set and
// way of the L1 data cache (its geometry from CCSIDR), then enable.
void enable_caches() {
  data_sync_barrier();
  instruction_sync_barrier();
  write32(h7::kScbIciallu, 0);
  data_sync_barrier();
  instruction_sync_barrier();
  set_bits(h7::kScbCcr, h7::kCcrIc);
  data_sync_barrier();
  instruction_sync_barrier();

  write32(h7::kScbCsselr, 0);  // level 1, data
  data_sync_barrier();
  const std::uint32_t ccsidr = read32(h7::kScbCcsidr);
  const std::uint32_t sets = ((ccsidr >> 13) & 0x7FFF) + 1;
  const std::uint32_t ways = ((ccsidr >> 3) & 0x3FF) + 1;
  const std::uint32_t set_shift = (ccsidr & 0x7) + 4;  // log2 of the line length in bytes
  const auto way_shift = static_cast<std::uint32_t>(ways > 1 ? __builtin_clz(ways - 1) : 0);
  for (std::uint32_t set = 0; set < sets; ++set) {
    for (std::uint32_t way = 0; way < ways; ++way) {
      write32(h7::kScbDcisw, (set << set_shift) | (ways > 1 ? way << way_shift : 0));
    }
  }
  data_sync_barrier();
  set_bits(h7::kScbCcr, h7::kCcrDc);
  data_sync_barrier();
  instruction_sync_barrier();
}

/// The LDO supplies the core (the NUCLEO's wiring); VOS1, then VOS0 with the
/// overdrive when `vos0`. RM0433: the supply configuration is written once
/// after reset, then ACTVOSRDY; VOS0 only from VOS1.
bool set_voltage_scaling(bool vos0) {
  write32(h7::kPwrCr3, (read32(h7::kPwrCr3) & ~(h7::kCr3Bypass | h7::kCr3ScuEn)) | h7::kCr3LdoEn);
  if (!wait_set(h7::kPwrCsr1, h7::kCsr1ActVosRdy, h7::kCsr1ActVosRdy)) {
    return false;
  }
  write32(h7::kPwrD3cr,
          (read32(h7::kPwrD3cr) & ~(h7::kD3crVosMask << h7::kD3crVosShift)) | (h7::kD3crVos1 << h7::kD3crVosShift));
  if (!wait_set(h7::kPwrD3cr, h7::kD3crVosRdy, h7::kD3crVosRdy)) {
    return false;
  }
  if (vos0) {
    set_bits(h7::kRccApb4enr, h7::kApb4enrSyscfg);
    (void)read32(h7::kRccApb4enr);  // the enable takes effect before SYSCFG is written
    set_bits(h7::kSyscfgPwrcr, h7::kPwrcrOden);
    return wait_set(h7::kPwrD3cr, h7::kD3crVosRdy, h7::kD3crVosRdy);
  }
  return true;
}

/// PLL1 from the HSE: 8 MHz / 1 * N, P /2 (SYSCLK), Q (the FDCAN's 80 MHz), R /2.
bool start_pll1(std::uint32_t divn, std::uint32_t divq) {
  write32(h7::kRccPllckselr,
          (read32(h7::kRccPllckselr) & ~(h7::kPllckselrDivm1Mask << h7::kPllckselrDivm1Shift) & ~std::uint32_t{0x3}) |
              h7::kPllckselrSrcHse | (1U << h7::kPllckselrDivm1Shift));
  write32(h7::kRccPllcfgr, (read32(h7::kRccPllcfgr) & ~h7::kPllcfgrPll1Mask) | h7::kPllcfgrPll1Rge8To16MHz |
                               h7::kPllcfgrDivp1En | h7::kPllcfgrDivq1En | h7::kPllcfgrDivr1En);
  constexpr std::uint32_t kDivP = 2;
  constexpr std::uint32_t kDivR = 2;
  write32(h7::kRccPll1divr, ((divn - 1) << h7::kPll1divrNShift) | ((kDivP - 1) << h7::kPll1divrPShift) |
                                ((divq - 1) << h7::kPll1divrQShift) | ((kDivR - 1) << h7::kPll1divrRShift));
  set_bits(h7::kRccCr, h7::kCrPll1On);
  return wait_set(h7::kRccCr, h7::kCrPll1Rdy, h7::kCrPll1Rdy);
}

/// The clock tree of nucleo_h743zi.hpp. Anything that does not come up
/// leaves the core on the 64 MHz HSI, which the console then says.
void init_clocks() {
  g_clocks.revision = read32(h7::kDbgmcuIdc) >> h7::kRevIdShift;
  const bool fast = g_clocks.revision != h7::kRevY;  // revision V and later: 480 MHz at VOS0
  if (!set_voltage_scaling(fast)) {
    return;
  }
  g_clocks.vos0 = fast;
  set_bits(h7::kRccCr, h7::kCrHseBypass);
  set_bits(h7::kRccCr, h7::kCrHseOn);
  if (!wait_set(h7::kRccCr, h7::kCrHseRdy, h7::kCrHseRdy)) {
    return;
  }
  g_clocks.hse_ok = true;
  const std::uint32_t divn = fast ? 120 : 100;  // VCO 960 or 800 MHz
  const std::uint32_t divq = fast ? 12 : 10;    // 80 MHz either way
  if (!start_pll1(divn, divq)) {
    return;
  }
  // Flash wait states for the AXI clock before it rises (RM0433, FLASH_ACR table):
  // 240 MHz at VOS0: 4 WS, WRHIGHFREQ 2; 200 MHz at VOS1: 2 WS, WRHIGHFREQ 2.
  const std::uint32_t latency = fast ? 4 : 2;
  write32(h7::kFlashAcr, (read32(h7::kFlashAcr) & ~(h7::kAcrLatencyMask | h7::kAcrWrHighFreqMask)) | latency |
                             (2U << h7::kAcrWrHighFreqShift));
  if ((read32(h7::kFlashAcr) & h7::kAcrLatencyMask) != latency) {
    return;
  }
  write32(h7::kRccD1cfgr, h7::kD1cfgrHpreDiv2 | (h7::kPpreDiv2 << h7::kD1cfgrD1ppreShift));
  write32(h7::kRccD2cfgr, (h7::kPpreDiv2 << h7::kD2cfgrD2ppre1Shift) | (h7::kPpreDiv2 << h7::kD2cfgrD2ppre2Shift));
  write32(h7::kRccD3cfgr, h7::kPpreDiv2 << h7::kD3cfgrD3ppreShift);
  write32(h7::kRccCfgr, (read32(h7::kRccCfgr) & ~h7::kCfgrSwMask) | h7::kCfgrSwPll1);
  if (!wait_set(h7::kRccCfgr, h7::kCfgrSwMask << h7::kCfgrSwsShift, h7::kCfgrSwPll1 << h7::kCfgrSwsShift)) {
    return;
  }
  g_clocks.sysclk_hz = kHseHz * divn / 2;
  g_clocks.hclk_hz = g_clocks.sysclk_hz / 2;
  g_clocks.pclk1_hz = g_clocks.hclk_hz / 2;
  g_clocks.apb1_timer_hz = g_clocks.pclk1_hz * 2;  // APB prescaler /2: the timers run at twice PCLK1
  g_clocks.fdcan_kernel_hz = kHseHz * divn / divq;
}

/// GPIO pin `pin` of `port` to alternate function `af` (push-pull, high speed).
void pin_alternate(Address port, std::uint32_t pin, std::uint32_t af, bool pull_up) {
  const std::uint32_t two = pin * 2;
  write32(port + h7::kGpioModer, (read32(port + h7::kGpioModer) & ~(3U << two)) | (h7::kModeAlternate << two));
  write32(port + h7::kGpioOspeedr, (read32(port + h7::kGpioOspeedr) & ~(3U << two)) | (h7::kSpeedHigh << two));
  write32(port + h7::kGpioPupdr,
          (read32(port + h7::kGpioPupdr) & ~(3U << two)) | ((pull_up ? h7::kPullUp : 0U) << two));
  const Address afr = port + (pin < 8 ? h7::kGpioAfrl : h7::kGpioAfrh);
  const std::uint32_t four = (pin % 8) * 4;
  write32(afr, (read32(afr) & ~(0xFU << four)) | (af << four));
}

void init_console() {
  set_bits(h7::kRccAhb4enr, h7::kAhb4enrGpiod | h7::kAhb4enrGpioc);
  set_bits(h7::kRccApb1lenr, h7::kApb1lenrUsart3);
  (void)read32(h7::kRccApb1lenr);
  pin_alternate(h7::kGpiod, 8, h7::kAfUsart3, false);
  pin_alternate(h7::kGpiod, 9, h7::kAfUsart3, true);
  // The button's pin to input: the STM32H7's GPIO pins reset to analog mode, where IDR reads 0.
  write32(h7::kGpioc + h7::kGpioModer,
          (read32(h7::kGpioc + h7::kGpioModer) & ~(3U << (kButtonPin * 2))) | (h7::kModeInput << (kButtonPin * 2)));
  write32(h7::kUsart3 + h7::kUsartCr1, 0);
  write32(h7::kUsart3 + h7::kUsartBrr, (g_clocks.pclk1_hz + kConsoleBaud / 2) / kConsoleBaud);  // oversampling 16
  write32(h7::kUsart3 + h7::kUsartCr1, h7::kCr1Ue | h7::kCr1Te | h7::kCr1Re);
  console_init(&board_put_byte);
}

void report_clocks() {
  put("board: NUCLEO-H743ZI rev=");
  put_hex32(g_clocks.revision);
  put(" sysclk_hz=");
  put_u64(g_clocks.sysclk_hz);
  put(" fdcan_kernel_hz=");
  put_u64(g_clocks.fdcan_kernel_hz);
  put(g_clocks.vos0 ? " vos0" : " vos1");
  put(g_clocks.hse_ok ? "" : " (HSE did not start: HSI 64 MHz, no FDCAN clock)");
  put("\n");
}

}  // namespace

namespace nucleo {

const Clocks& clocks() { return g_clocks; }

bool fdcan1_enable() {
  if (g_clocks.fdcan_kernel_hz == 0) {
    return false;
  }
  write32(stm32h743::kRccD2ccip1r,
          (read32(stm32h743::kRccD2ccip1r) & ~(stm32h743::kFdcanSelMask << stm32h743::kD2ccip1rFdcanSelShift)) |
              (stm32h743::kFdcanSelPll1Q << stm32h743::kD2ccip1rFdcanSelShift));
  set_bits(stm32h743::kRccApb1henr, stm32h743::kApb1henrFdcan);
  (void)read32(stm32h743::kRccApb1henr);
  pin_alternate(stm32h743::kGpiod, 0, stm32h743::kAfFdcan1, false);
  pin_alternate(stm32h743::kGpiod, 1, stm32h743::kAfFdcan1, false);
  return true;
}

bool user_button_pressed() { return (read32(stm32h743::kGpioc + stm32h743::kGpioIdr) & (1U << kButtonPin)) != 0; }

}  // namespace nucleo

void board_put_byte(char byte) {
  const Address base = stm32h743::kUsart3;
  while ((read32(base + stm32h743::kUsartIsr) & stm32h743::kIsrTxe) == 0) {
  }
  write32(base + stm32h743::kUsartTdr, static_cast<std::uint8_t>(byte));
}

void board_init() {
  enable_caches();
  init_clocks();
  init_console();
  report_clocks();
  board_clock_start();
}

// No semihosting host on a board: say the status, let the console drain,
// then stop with the interrupts masked (the tick with them). The FDCAN
// keeps sending what the fault action queued (the drives' stop).
void board_exit(std::uint32_t status) {
  board_tick_stop();
  put("board: stopped, status=");
  put_u64(status);
  put("\n");
  (void)wait_set(stm32h743::kUsart3 + stm32h743::kUsartIsr, stm32h743::kIsrTc, stm32h743::kIsrTc);
  disable_interrupts();
  for (;;) {
    wait_for_interrupt();
  }
}

void board_clock_start() {
  const Address base = stm32h743::kTim2;
  set_bits(stm32h743::kRccApb1lenr, stm32h743::kApb1lenrTim2);
  (void)read32(stm32h743::kRccApb1lenr);
  write32(base + stm32h743::kTimCr1, 0);
  const std::uint32_t count_hz = g_clocks.apb1_timer_hz % kClockCountHz == 0 ? kClockCountHz : kFallbackClockCountHz;
  g_clock_period_ns = kNsPerSecond / count_hz;
  write32(base + stm32h743::kTimPsc, g_clocks.apb1_timer_hz / count_hz - 1);
  write32(base + stm32h743::kTimArr, 0xFFFFFFFF);
  write32(base + stm32h743::kTimEgr, stm32h743::kTimUif);  // load the prescaler now
  write32(base + stm32h743::kTimSr, 0);
  write32(base + stm32h743::kTimCr1, stm32h743::kTimCr1Cen);
}

std::uint64_t board_clock_resolution_ns() { return g_clock_period_ns; }

std::uint64_t BoardClock::DoNowNs() const {
  const std::uint32_t count = read32(stm32h743::kTim2 + stm32h743::kTimCnt);
  if (count < last_count_) {
    high_ += kCounterWrap;
  }
  last_count_ = count;
  return (high_ + count) * g_clock_period_ns;
}

// TIM6 counts microseconds and overflows every period: its update
// interrupt is the tick.
bool board_tick_start(std::uint64_t period_ns, TickHandler handler) {
  const std::uint64_t counts = period_ns / (kNsPerSecond / kTickCountHz);
  if (counts == 0 || counts - 1 > stm32h743::kTim6MaxArr || handler == nullptr) {
    return false;
  }
  g_tick_handler = handler;
  const Address base = stm32h743::kTim6;
  set_bits(stm32h743::kRccApb1lenr, stm32h743::kApb1lenrTim6);
  (void)read32(stm32h743::kRccApb1lenr);
  write32(base + stm32h743::kTimCr1, stm32h743::kTimCr1Urs);
  write32(base + stm32h743::kTimPsc, g_clocks.apb1_timer_hz / kTickCountHz - 1);
  write32(base + stm32h743::kTimArr, static_cast<std::uint32_t>(counts - 1));
  write32(base + stm32h743::kTimEgr, stm32h743::kTimUif);  // load PSC and ARR
  write32(base + stm32h743::kTimSr, 0);
  write32(base + stm32h743::kTimDier, stm32h743::kTimUif);
  armv7m::nvic_enable(stm32h743::kIrqTim6Dac);
  write32(base + stm32h743::kTimCr1, stm32h743::kTimCr1Urs | stm32h743::kTimCr1Cen);
  return true;
}

void board_tick_stop() {
  write32(stm32h743::kTim6 + stm32h743::kTimCr1, 0);
  armv7m::nvic_disable(stm32h743::kIrqTim6Dac);
}

void board_tick_on_trigger(TickHandler handler) {
  g_tick_handler = handler;
  write32(armv7m::kScbShpr3, (read32(armv7m::kScbShpr3) & ~(armv7m::kLowestPriority << armv7m::kShpr3PendSvShift)) |
                                 (armv7m::kLowestPriority << armv7m::kShpr3PendSvShift));
}

void board_tick_trigger() { write32(armv7m::kScbIcsr, armv7m::kIcsrPendSvSet); }

}  // namespace robotenis::mcu

extern "C" void PendSV_Handler() {
  if (robotenis::mcu::g_tick_handler != nullptr) {
    robotenis::mcu::g_tick_handler();
  }
}

// The flag is cleared and the write read back first: otherwise the M7's
// write buffer can let the interrupt fire again on return.
extern "C" void Tim6Dac_Handler() {
  using namespace robotenis::mcu;
  write32(stm32h743::kTim6 + stm32h743::kTimSr, ~stm32h743::kTimUif);
  (void)read32(stm32h743::kTim6 + stm32h743::kTimSr);
  if (g_tick_handler != nullptr) {
    g_tick_handler();
  }
}

// FDCAN1's line 0 when an image takes it; the backend polls, so otherwise unexpected.
extern "C" __attribute__((weak)) void Fdcan1It0_Handler() { Unexpected_Handler(); }

// The vector table (common/vector_table.hpp), with this board's interrupts.
namespace {
constexpr auto make_board_vector_table() {
  auto t = robotenis::mcu::make_vector_table<robotenis::mcu::stm32h743::kIrqCount>(
      _stack_top, &Reset_Handler, &Fault_Handler, &PendSV_Handler, &Unexpected_Handler);
  robotenis::mcu::set_irq(t, robotenis::mcu::stm32h743::kIrqTim6Dac, &Tim6Dac_Handler);
  robotenis::mcu::set_irq(t, robotenis::mcu::stm32h743::kIrqFdcan1It0, &Fdcan1It0_Handler);
  return t;
}
}  // namespace

__attribute__((section(".isr_vector"), used)) const auto g_vector_table = make_board_vector_table();
