// The memory map and interrupt lines of the MPS2 FPGA image AN500 (a
// Cortex-M7 with a double-precision FPU), from ARM Application Note AN500 and
// as QEMU 7.2's `-M mps2-an500` builds it. No flash: the image is loaded into
// the code SSRAM at 0x0, and the data lives in the SSRAM at 0x20000000.
#pragma once

#include <cstdint>

#include "common/mmio.hpp"

namespace robotenis::mcu::mps2_an500 {

inline constexpr std::uint32_t kSystemClock_Hz = 25'000'000;  // SYSCLK = PCLK = the CPU clock

inline constexpr Address kTimer0Base = 0x40000000;
inline constexpr Address kTimer1Base = 0x40001000;
inline constexpr Address kUart0Base = 0x40004000;
inline constexpr Address kUart1Base = 0x40005000;

// External interrupt numbers (vector table index minus 16).
inline constexpr std::uint32_t kIrqUart0Rx = 0;
inline constexpr std::uint32_t kIrqUart0Tx = 1;
inline constexpr std::uint32_t kIrqUart1Rx = 2;
inline constexpr std::uint32_t kIrqUart1Tx = 3;
inline constexpr std::uint32_t kIrqTimer0 = 8;
inline constexpr std::uint32_t kIrqTimer1 = 9;
inline constexpr std::uint32_t kIrqCount = 32;

}  // namespace robotenis::mcu::mps2_an500
