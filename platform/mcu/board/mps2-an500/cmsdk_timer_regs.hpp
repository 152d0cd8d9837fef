// The ARM CMSDK APB timer (Cortex-M System Design Kit TRM, ARM DDI 0479C,
// section 4.2): a 32-bit down counter at PCLK that reloads at zero and can
// raise an interrupt there. Offsets from the timer's base.
#pragma once

#include <cstdint>

#include "common/mmio.hpp"

namespace robotenis::mcu::cmsdk_timer {

inline constexpr Address kCtrl = 0x000;       // enables
inline constexpr Address kValue = 0x004;      // current count
inline constexpr Address kReload = 0x008;     // value loaded at zero
inline constexpr Address kIntStatus = 0x00C;  // read: interrupt pending; write 1: clear

inline constexpr std::uint32_t kCtrlEnable = 1U << 0;
inline constexpr std::uint32_t kCtrlExternalEnable = 1U << 1;  // count only while EXTIN is high
inline constexpr std::uint32_t kCtrlExternalClock = 1U << 2;   // count EXTIN edges instead of PCLK
inline constexpr std::uint32_t kCtrlInterruptEnable = 1U << 3;

inline constexpr std::uint32_t kIntPending = 1U << 0;
inline constexpr std::uint32_t kMaxReload = 0xFFFFFFFF;

}  // namespace robotenis::mcu::cmsdk_timer
