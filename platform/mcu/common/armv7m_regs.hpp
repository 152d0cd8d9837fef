// The Cortex-M7 core peripherals this board support uses, from the ARMv7-M
// Architecture Reference Manual (ARM DDI 0403E, chapter B3: the System
// Control Space): the System Control Block, SysTick and the NVIC. The same
// addresses on every Cortex-M7 (STM32H7, i.MX RT, QEMU's mps2-an500).
#pragma once

#include <cstdint>

#include "common/mmio.hpp"

namespace robotenis::mcu::armv7m {

// System Control Block (B3.2.2).
inline constexpr Address kScbCpuid = 0xE000ED00;
inline constexpr Address kScbIcsr = 0xE000ED04;
inline constexpr Address kScbVtor = 0xE000ED08;
inline constexpr Address kScbShpr3 = 0xE000ED20;  // priorities of PendSV (bits 23:16) and SysTick (31:24)
inline constexpr Address kScbShcsr = 0xE000ED24;
inline constexpr Address kScbCfsr = 0xE000ED28;   // MemManage, BusFault, UsageFault status
inline constexpr Address kScbHfsr = 0xE000ED2C;   // HardFault status
inline constexpr Address kScbMmfar = 0xE000ED34;  // MemManage fault address
inline constexpr Address kScbBfar = 0xE000ED38;   // BusFault address
inline constexpr Address kScbCpacr = 0xE000ED88;  // Coprocessor Access Control (B3.2.20)

// CPACR: full access (privileged and unprivileged) to CP10 and CP11, the FPU.
inline constexpr std::uint32_t kCpacrCp10Shift = 20;
inline constexpr std::uint32_t kCpacrCp11Shift = 22;
inline constexpr std::uint32_t kCpacrFullAccess = 0x3;
inline constexpr std::uint32_t kCpacrFpuFullAccess =
    (kCpacrFullAccess << kCpacrCp10Shift) | (kCpacrFullAccess << kCpacrCp11Shift);

// ICSR: set PendSV pending (B3.2.4).
inline constexpr std::uint32_t kIcsrPendSvSet = 1U << 28;
// SHPR3: PendSV's priority byte. The tick, pended by an interrupt that feeds it, runs below that
// interrupt (priority 0, the reset value) and, where a link drains its output in an interrupt of
// its own, above that one (kLowestPriority): the tick's frames go out after it, not inside it.
inline constexpr std::uint32_t kShpr3PendSvShift = 16;
inline constexpr std::uint32_t kLowestPriority = 0xFF;
inline constexpr std::uint32_t kTickPriority = 0x80;

// SHCSR: enables of the configurable faults (else they escalate to HardFault).
inline constexpr std::uint32_t kShcsrMemFaultEnable = 1U << 16;
inline constexpr std::uint32_t kShcsrBusFaultEnable = 1U << 17;
inline constexpr std::uint32_t kShcsrUsageFaultEnable = 1U << 18;

// SysTick (B3.3): a 24-bit down counter at the processor clock.
inline constexpr Address kSysTickCsr = 0xE000E010;  // control and status
inline constexpr Address kSysTickRvr = 0xE000E014;  // reload value
inline constexpr Address kSysTickCvr = 0xE000E018;  // current value (any write clears it)
inline constexpr std::uint32_t kSysTickEnable = 1U << 0;
inline constexpr std::uint32_t kSysTickInterrupt = 1U << 1;
inline constexpr std::uint32_t kSysTickProcessorClock = 1U << 2;
inline constexpr std::uint32_t kSysTickCountFlag = 1U << 16;
inline constexpr std::uint32_t kSysTickMaxReload = 0x00FFFFFF;

// NVIC (B3.4): one enable bit per external interrupt, 32 to a word.
inline constexpr Address kNvicIser0 = 0xE000E100;  // set-enable
inline constexpr Address kNvicIcer0 = 0xE000E180;  // clear-enable
inline constexpr Address kNvicIcpr0 = 0xE000E280;  // clear-pending
inline constexpr Address kNvicIpr0 = 0xE000E400;   // priorities: a byte per interrupt, 4 to a word
inline constexpr std::uint32_t kNvicIrqsPerWord = 32;
inline constexpr std::uint32_t kPrioritiesPerWord = 4;
inline constexpr std::uint32_t kPriorityBits = 8;
inline constexpr std::uint32_t kPriorityMask = 0xFF;
inline constexpr std::uint32_t kRegisterStride = 4;

/// Lower numbers preempt higher ones; a core implements the top bits of the byte only.
inline void nvic_set_priority(std::uint32_t irq, std::uint32_t priority) {
  const Address reg = kNvicIpr0 + kRegisterStride * (irq / kPrioritiesPerWord);
  const std::uint32_t shift = kPriorityBits * (irq % kPrioritiesPerWord);
  write32(reg, (read32(reg) & ~(kPriorityMask << shift)) | ((priority & kPriorityMask) << shift));
}

inline void nvic_enable(std::uint32_t irq) {
  write32(kNvicIcpr0 + kRegisterStride * (irq / kNvicIrqsPerWord), 1U << (irq % kNvicIrqsPerWord));
  write32(kNvicIser0 + kRegisterStride * (irq / kNvicIrqsPerWord), 1U << (irq % kNvicIrqsPerWord));
}

inline void nvic_disable(std::uint32_t irq) {
  write32(kNvicIcer0 + kRegisterStride * (irq / kNvicIrqsPerWord), 1U << (irq % kNvicIrqsPerWord));
}

}  // namespace robotenis::mcu::armv7m
