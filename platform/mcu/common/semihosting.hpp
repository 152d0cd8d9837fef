// ARM semihosting (the "Semihosting for AArch32 and AArch64" specification,
// ARM IHI 0077): requests to the debugger, or to QEMU with
// `-semihosting-config enable=on,target=native`, through BKPT 0xAB.
// Used for one thing on the MCU: ending the run with the firmware's status,
// which QEMU then returns as its own exit status.
#pragma once

#include <cstdint>

namespace robotenis::mcu::semihosting {

inline constexpr std::uint32_t kSysWrite0 = 0x04;        // write a zero-terminated string
inline constexpr std::uint32_t kSysExitExtended = 0x20;  // exit with a reason and a status
inline constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;

/// Writes `text` to the host's console (QEMU: its stderr/stdout).
void write0(const char* text);

/// Ends the program with `status` (0 success): never returns. Without a
/// semihosting host it stops at a breakpoint, then spins.
[[noreturn]] void exit(std::uint32_t status);

}  // namespace robotenis::mcu::semihosting
