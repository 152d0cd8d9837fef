// The ARM CMSDK APB UART (Cortex-M System Design Kit TRM, ARM DDI 0479C,
// section 4.3), as QEMU's mps2-an500 models it: 8N1, a one-byte buffer each
// way, a baud-rate divider of at least 16. Offsets from the UART's base.
#pragma once

#include <cstdint>

#include "common/mmio.hpp"

namespace robotenis::mcu::cmsdk_uart {

inline constexpr Address kData = 0x000;       // write: transmit a byte; read: the received byte
inline constexpr Address kState = 0x004;      // buffer full and overrun flags
inline constexpr Address kCtrl = 0x008;       // enables
inline constexpr Address kIntStatus = 0x00C;  // read: pending interrupts; write 1: clear
inline constexpr Address kBaudDiv = 0x010;    // PCLK cycles per bit, >= kMinBaudDiv

inline constexpr std::uint32_t kStateTxFull = 1U << 0;
inline constexpr std::uint32_t kStateRxFull = 1U << 1;
inline constexpr std::uint32_t kStateTxOverrun = 1U << 2;
inline constexpr std::uint32_t kStateRxOverrun = 1U << 3;

inline constexpr std::uint32_t kCtrlTxEnable = 1U << 0;
inline constexpr std::uint32_t kCtrlRxEnable = 1U << 1;
inline constexpr std::uint32_t kCtrlTxInterrupt = 1U << 2;
inline constexpr std::uint32_t kCtrlRxInterrupt = 1U << 3;
inline constexpr std::uint32_t kCtrlTxOverrunInterrupt = 1U << 4;
inline constexpr std::uint32_t kCtrlRxOverrunInterrupt = 1U << 5;

inline constexpr std::uint32_t kIntTx = 1U << 0;
inline constexpr std::uint32_t kIntRx = 1U << 1;
inline constexpr std::uint32_t kIntTxOverrun = 1U << 2;
inline constexpr std::uint32_t kIntRxOverrun = 1U << 3;

inline constexpr std::uint32_t kMinBaudDiv = 16;

}  // namespace robotenis::mcu::cmsdk_uart
