// What an application asks of a board: a console, a monotonic clock for the
// scheduler, and the periodic tick interrupt whose handler is the
// scheduler's tick. Each board implements it (board/<board>/board.cpp).
#pragma once

#include <cstdint>

#include "scheduler/clock.hpp"

namespace robotenis::mcu {

/// Writes one byte to the console UART (waits while its buffer is full).
void board_put_byte(char byte);

/// The scheduler's clock: a free-running hardware counter, in nanoseconds.
/// Its resolution is one counter period (board_clock_resolution_ns()). It
/// must be read at least once per counter wrap (171 s on mps2-an500).
class BoardClock final : public Clock {
 private:
  std::uint64_t DoNowNs() const override;
  mutable std::uint32_t last_count_ = 0;
  mutable std::uint64_t high_ = 0;  // counts of the completed wraps
};

/// Starts the clock's counter; call once before the first now_ns().
void board_clock_start();
/// [ns] One count of the clock.
std::uint64_t board_clock_resolution_ns();

/// The handler of the periodic tick interrupt.
using TickHandler = void (*)();
/// Starts the tick interrupt every `period_ns` (SysTick); false when the
/// period does not fit the counter.
bool board_tick_start(std::uint64_t period_ns, TickHandler handler);
void board_tick_stop();

/// The tick on an event instead of a timer (the processor-in-the-loop run:
/// the arrival of the plant's SYNC): `handler` runs in PendSV, at the lowest
/// priority, each time board_tick_trigger() is called (from an interrupt).
void board_tick_on_trigger(TickHandler handler);
void board_tick_trigger();

}  // namespace robotenis::mcu
