// Text output of the MCU programs, one line at a time, over whatever byte
// sink the board gives (a UART). Integers only: the images carry no printf,
// so no floating-point formatting code and none of its heap use.
#pragma once

#include <cstdint>

#include "scheduler/scheduler.hpp"

namespace robotenis::mcu {

/// Where the console's bytes go; the board sets it before the first write.
using PutByte = void (*)(char byte);
void console_init(PutByte sink);

void put(const char* text);
void put_u64(std::uint64_t value);
void put_i64(std::int64_t value);
void put_hex32(std::uint32_t value);
/// One line `key=value` (the form the test scripts read).
void put_kv(const char* key, std::uint64_t value);
/// One line a task of `scheduler`: `task=NAME max_ns=.. mean_ns=.. failures=..`.
void put_task_stats(const Scheduler& scheduler);

}  // namespace robotenis::mcu
