// The bare-metal run time every MCU image shares: the reset sequence (FPU
// on, .data copied, .bss zeroed, stack painted, static constructors), the
// fault report, the painted-stack high-water mark, and the board hooks each
// board implements (board/<board>/board.cpp).
//
// No heap, no exceptions, no OS: the image has no malloc, and operator
// delete (referenced by virtual destructors) traps.
#pragma once

#include <cstddef>
#include <cstdint>

namespace robotenis::mcu {

/// Exit statuses of the images (returned by QEMU through semihosting).
inline constexpr std::uint32_t kExitOk = 0;
inline constexpr std::uint32_t kExitTestFailed = 1;
inline constexpr std::uint32_t kExitStackOverflow = 2;
inline constexpr std::uint32_t kExitFault = 3;
inline constexpr std::uint32_t kExitUnexpectedInterrupt = 4;
inline constexpr std::uint32_t kExitHeapUse = 5;

/// The word the unused stack is filled with at reset.
inline constexpr std::uint32_t kStackPaint = 0xC0FFEE5A;

/// [bytes] The deepest the main stack has been since reset: the painted
/// words overwritten, counted from the top.
std::size_t stack_high_water_bytes();
/// Paints the stack again below the caller's frame, so that the next
/// stack_high_water_bytes() measures what runs from here on (the tick).
void repaint_stack();
/// [bytes] The size of the main stack (the linker script's reservation).
std::size_t stack_size_bytes();
/// True when the lowest stack word was overwritten: the stack (nearly) overflowed.
bool stack_exhausted();

/// Called first by the fault handlers, before the report: a board or an
/// application puts its drives in a safe state here (disable, brake). It
/// must not rely on the heap or the faulting code's state.
using FaultAction = void (*)();
void set_fault_action(FaultAction action);

// Board hooks (one implementation per board).
void board_init();                                   // clocks, console UART
[[noreturn]] void board_exit(std::uint32_t status);  // end the run with `status`

}  // namespace robotenis::mcu

/// The application's entry, called by the reset handler after board_init().
/// Its return value is the run's exit status.
int mcu_main();
