// What the NUCLEO-H743ZI board support gives beyond common/board.hpp: the
// clock tree it set up, FDCAN1 on its pins, the user button.
//
// Clock tree (board.cpp): HSE 8 MHz in bypass (the ST-LINK's MCO) -> DIVM1 1
// -> PLL1 VCO 960 MHz (DIVN1 120) -> P /2 = 480 MHz SYSCLK, Q /12 = 80 MHz
// the FDCAN kernel clock; AXI/AHB 240 MHz, APB1..4 120 MHz, the APB1
// timers 240 MHz; VOS0 (VOS1 + overdrive), flash 4 wait states. On silicon
// revision Y (400 MHz at most, no VOS0) the same tree with DIVN1 100 and
// Q /10: 400 MHz at VOS1, 200/100 MHz, still 80 MHz for the FDCAN.
#pragma once

#include <cstdint>

namespace robotenis::mcu::nucleo {

struct Clocks {
  std::uint32_t sysclk_hz = 64'000'000;  // HSI until the PLL runs
  std::uint32_t hclk_hz = 64'000'000;
  std::uint32_t pclk1_hz = 64'000'000;
  std::uint32_t apb1_timer_hz = 64'000'000;
  std::uint32_t fdcan_kernel_hz = 0;  // 0: no kernel clock (the HSE did not start)
  std::uint32_t revision = 0;         // DBGMCU_IDC.REV_ID
  bool vos0 = false;
  bool hse_ok = false;
};

/// The clocks as board_init() left them.
const Clocks& clocks();

/// FDCAN1's bus clock on, PD0 (FDCAN1_RX) and PD1 (FDCAN1_TX) to AF9.
/// False when no kernel clock runs (the FDCAN could not be timed).
bool fdcan1_enable();

/// The blue user button B1 (PC13; high while pressed).
bool user_button_pressed();

}  // namespace robotenis::mcu::nucleo
