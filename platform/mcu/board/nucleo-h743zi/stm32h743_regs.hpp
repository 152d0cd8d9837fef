// The STM32H743 peripherals the NUCLEO-H743ZI board support uses, from the
// reference manual RM0433 (addresses in its memory map, fields in each
// peripheral's register description) and the Cortex-M7's cache maintenance
// registers (ARMv7-M ARM B3.2, Cortex-M7 TRM). Only what is written or read.
#pragma once

#include <cstdint>

#include "common/mmio.hpp"

namespace robotenis::mcu::stm32h743 {

// ---- RCC (reset and clock control) ----
inline constexpr Address kRcc = 0x58024400;
inline constexpr Address kRccCr = kRcc + 0x000;
inline constexpr Address kRccCfgr = kRcc + 0x010;
inline constexpr Address kRccD1cfgr = kRcc + 0x018;
inline constexpr Address kRccD2cfgr = kRcc + 0x01C;
inline constexpr Address kRccD3cfgr = kRcc + 0x020;
inline constexpr Address kRccPllckselr = kRcc + 0x028;
inline constexpr Address kRccPllcfgr = kRcc + 0x02C;
inline constexpr Address kRccPll1divr = kRcc + 0x030;
inline constexpr Address kRccD2ccip1r = kRcc + 0x050;
inline constexpr Address kRccAhb4enr = kRcc + 0x0E0;
inline constexpr Address kRccApb1lenr = kRcc + 0x0E8;
inline constexpr Address kRccApb1henr = kRcc + 0x0EC;
inline constexpr Address kRccApb4enr = kRcc + 0x0F4;

inline constexpr std::uint32_t kCrHseOn = 1U << 16;
inline constexpr std::uint32_t kCrHseRdy = 1U << 17;
inline constexpr std::uint32_t kCrHseBypass = 1U << 18;  // an external clock (the ST-LINK's MCO), no crystal
inline constexpr std::uint32_t kCrPll1On = 1U << 24;
inline constexpr std::uint32_t kCrPll1Rdy = 1U << 25;

inline constexpr std::uint32_t kCfgrSwMask = 0x7;  // SW 2:0, SWS 5:3
inline constexpr std::uint32_t kCfgrSwsShift = 3;
inline constexpr std::uint32_t kCfgrSwPll1 = 3;

inline constexpr std::uint32_t kD1cfgrHpreDiv2 = 0x8;    // HPRE 3:0 = 1000: AXI/AHB = sys_d1cpre / 2
inline constexpr std::uint32_t kPpreDiv2 = 0x4;          // a D*PPRE* field = 100: APB = AHB / 2
inline constexpr std::uint32_t kD1cfgrD1ppreShift = 4;   // APB3
inline constexpr std::uint32_t kD2cfgrD2ppre1Shift = 4;  // APB1
inline constexpr std::uint32_t kD2cfgrD2ppre2Shift = 8;  // APB2
inline constexpr std::uint32_t kD3cfgrD3ppreShift = 4;   // APB4

inline constexpr std::uint32_t kPllckselrSrcHse = 2;  // PLLSRC 1:0
inline constexpr std::uint32_t kPllckselrDivm1Shift = 4;
inline constexpr std::uint32_t kPllckselrDivm1Mask = 0x3F;
inline constexpr std::uint32_t kPllcfgrPll1Rge8To16MHz = 3U << 2;  // PLL1RGE: input 8..16 MHz
inline constexpr std::uint32_t kPllcfgrPll1VcoMedium = 1U << 1;    // PLL1VCOSEL = 1: 150..420 MHz (kept 0: wide)
inline constexpr std::uint32_t kPllcfgrPll1FracEn = 1U << 0;
inline constexpr std::uint32_t kPllcfgrDivp1En = 1U << 16;
inline constexpr std::uint32_t kPllcfgrDivq1En = 1U << 17;
inline constexpr std::uint32_t kPllcfgrDivr1En = 1U << 18;
inline constexpr std::uint32_t kPllcfgrPll1Mask = 0x000F | (0x7U << 16);
inline constexpr std::uint32_t kPll1divrNShift = 0;  // each field holds the divider minus one
inline constexpr std::uint32_t kPll1divrPShift = 9;
inline constexpr std::uint32_t kPll1divrQShift = 16;
inline constexpr std::uint32_t kPll1divrRShift = 24;

inline constexpr std::uint32_t kD2ccip1rFdcanSelShift = 28;  // FDCANSEL 29:28
inline constexpr std::uint32_t kFdcanSelMask = 0x3;
inline constexpr std::uint32_t kFdcanSelPll1Q = 1;

inline constexpr std::uint32_t kAhb4enrGpioc = 1U << 2;
inline constexpr std::uint32_t kAhb4enrGpiod = 1U << 3;
inline constexpr std::uint32_t kApb1lenrTim2 = 1U << 0;
inline constexpr std::uint32_t kApb1lenrTim6 = 1U << 4;
inline constexpr std::uint32_t kApb1lenrUsart3 = 1U << 18;
inline constexpr std::uint32_t kApb1henrFdcan = 1U << 8;
inline constexpr std::uint32_t kApb4enrSyscfg = 1U << 1;

// ---- PWR, SYSCFG: supply and voltage scaling ----
inline constexpr Address kPwr = 0x58024800;
inline constexpr Address kPwrCsr1 = kPwr + 0x004;
inline constexpr Address kPwrCr3 = kPwr + 0x00C;
inline constexpr Address kPwrD3cr = kPwr + 0x018;
inline constexpr std::uint32_t kCr3Bypass = 1U << 0;
inline constexpr std::uint32_t kCr3LdoEn = 1U << 1;
inline constexpr std::uint32_t kCr3ScuEn = 1U << 2;
inline constexpr std::uint32_t kCsr1ActVosRdy = 1U << 13;
inline constexpr std::uint32_t kD3crVosShift = 14;
inline constexpr std::uint32_t kD3crVosMask = 0x3;
inline constexpr std::uint32_t kD3crVos1 = 0x3;  // VOS 11: scale 1 (VOS0 is VOS1 + SYSCFG_PWRCR.ODEN)
inline constexpr std::uint32_t kD3crVosRdy = 1U << 13;
inline constexpr Address kSyscfgPwrcr = 0x58000400 + 0x02C;
inline constexpr std::uint32_t kPwrcrOden = 1U << 0;  // overdrive: VOS0

// ---- FLASH ----
inline constexpr Address kFlashAcr = 0x52002000;
inline constexpr std::uint32_t kAcrLatencyMask = 0xF;
inline constexpr std::uint32_t kAcrWrHighFreqShift = 4;
inline constexpr std::uint32_t kAcrWrHighFreqMask = 0x3U << 4;

// ---- DBGMCU: the silicon revision ----
inline constexpr Address kDbgmcuIdc = 0x5C001000;
inline constexpr std::uint32_t kRevIdShift = 16;
inline constexpr std::uint32_t kRevY = 0x1003;  // 400 MHz at most
inline constexpr std::uint32_t kRevV = 0x2003;  // 480 MHz at VOS0

// ---- GPIO ----
inline constexpr Address kGpioc = 0x58020800;
inline constexpr Address kGpiod = 0x58020C00;
inline constexpr Address kGpioModer = 0x00;
inline constexpr Address kGpioOspeedr = 0x08;
inline constexpr Address kGpioPupdr = 0x0C;
inline constexpr Address kGpioIdr = 0x10;
inline constexpr Address kGpioAfrl = 0x20;
inline constexpr Address kGpioAfrh = 0x24;
inline constexpr std::uint32_t kModeInput = 0;
inline constexpr std::uint32_t kModeAlternate = 2;
inline constexpr std::uint32_t kSpeedHigh = 2;
inline constexpr std::uint32_t kPullUp = 1;
inline constexpr std::uint32_t kAfUsart3 = 7;  // PD8 TX, PD9 RX
inline constexpr std::uint32_t kAfFdcan1 = 9;  // PD0 RX, PD1 TX

// ---- USART3 (the ST-LINK's virtual COM port) ----
inline constexpr Address kUsart3 = 0x40004800;
inline constexpr Address kUsartCr1 = 0x00;
inline constexpr Address kUsartBrr = 0x0C;
inline constexpr Address kUsartIsr = 0x1C;
inline constexpr Address kUsartTdr = 0x28;
inline constexpr std::uint32_t kCr1Ue = 1U << 0;
inline constexpr std::uint32_t kCr1Re = 1U << 2;
inline constexpr std::uint32_t kCr1Te = 1U << 3;
inline constexpr std::uint32_t kIsrTc = 1U << 6;
inline constexpr std::uint32_t kIsrTxe = 1U << 7;

// ---- TIM2 (32-bit, the clock) and TIM6 (basic, the tick) ----
inline constexpr Address kTim2 = 0x40000000;
inline constexpr Address kTim6 = 0x40001000;
inline constexpr Address kTimCr1 = 0x00;
inline constexpr Address kTimDier = 0x0C;
inline constexpr Address kTimSr = 0x10;
inline constexpr Address kTimEgr = 0x14;
inline constexpr Address kTimCnt = 0x24;
inline constexpr Address kTimPsc = 0x28;
inline constexpr Address kTimArr = 0x2C;
inline constexpr std::uint32_t kTimCr1Cen = 1U << 0;
inline constexpr std::uint32_t kTimCr1Urs = 1U << 2;  // only an overflow raises the update interrupt
inline constexpr std::uint32_t kTimUif = 1U << 0;     // SR: update flag; DIER: its interrupt; EGR: UG
inline constexpr std::uint32_t kTim6MaxArr = 0xFFFF;

// ---- External interrupt numbers (RM0433 vector table) ----
inline constexpr std::uint32_t kIrqFdcan1It0 = 19;
inline constexpr std::uint32_t kIrqFdcan1It1 = 21;
inline constexpr std::uint32_t kIrqTim2 = 28;
inline constexpr std::uint32_t kIrqUsart3 = 39;
inline constexpr std::uint32_t kIrqTim6Dac = 54;
inline constexpr std::uint32_t kIrqCount = 150;

// ---- Cortex-M7 caches (ARMv7-M B3.2.2, cache maintenance at 0xE000EF50..) ----
inline constexpr Address kScbCcr = 0xE000ED14;
inline constexpr std::uint32_t kCcrDc = 1U << 16;
inline constexpr std::uint32_t kCcrIc = 1U << 17;
inline constexpr Address kScbCcsidr = 0xE000ED80;
inline constexpr Address kScbCsselr = 0xE000ED84;
inline constexpr Address kScbIciallu = 0xE000EF50;
inline constexpr Address kScbDcisw = 0xE000EF60;
inline constexpr Address kDhcsr = 0xE000EDF0;  // bit 0: a debugger is attached
inline constexpr std::uint32_t kDhcsrDebugEnabled = 1U << 0;

}  // namespace robotenis::mcu::stm32h743
