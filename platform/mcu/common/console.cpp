#include "common/console.hpp"

namespace robotenis::mcu {
namespace {

PutByte g_sink = nullptr;

constexpr int kMaxDecimalDigits = 20;  // 2^64 - 1 has 20 digits
constexpr int kHexDigits = 8;
constexpr std::uint32_t kNibbleBits = 4;
constexpr std::uint32_t kNibbleMask = 0xF;
constexpr std::uint64_t kDecimalBase = 10;
constexpr int kDecimalDigitsBeforeLetters = 10;

void put_char(char c) {
  if (g_sink != nullptr) {
    g_sink(c);
  }
}

}  // namespace

void console_init(PutByte sink) { g_sink = sink; }

void put(const char* text) {
  for (; *text != '\0'; ++text) {
    put_char(*text);
  }
}

void put_u64(std::uint64_t value) {
  char digits[kMaxDecimalDigits];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + static_cast<int>(value % kDecimalBase));
    value /= kDecimalBase;
  } while (value != 0 && n < kMaxDecimalDigits);
  while (n > 0) {
    put_char(digits[--n]);
  }
}

void put_i64(std::int64_t value) {
  if (value < 0) {
    put_char('-');
    put_u64(static_cast<std::uint64_t>(-(value + 1)) + 1);
    return;
  }
  put_u64(static_cast<std::uint64_t>(value));
}

void put_hex32(std::uint32_t value) {
  put("0x");
  for (int i = kHexDigits - 1; i >= 0; --i) {
    const auto nibble = static_cast<int>((value >> (kNibbleBits * static_cast<std::uint32_t>(i))) & kNibbleMask);
    put_char(static_cast<char>(nibble < kDecimalDigitsBeforeLetters ? '0' + nibble
                                                                    : 'a' + nibble - kDecimalDigitsBeforeLetters));
  }
}

void put_kv(const char* key, std::uint64_t value) {
  put(key);
  put_char('=');
  put_u64(value);
  put_char('\n');
}

void put_task_stats(const Scheduler& scheduler) {
  for (std::size_t i = 0; i < scheduler.task_count(); ++i) {
    const TaskStats* ts = scheduler.task_stats(i);
    put("task=");
    put(scheduler.task_name(i));
    put(" max_ns=");
    put_u64(ts->exec.max_ns);
    put(" mean_ns=");
    put_u64(ts->exec.mean_ns());
    put(" failures=");
    put_u64(ts->failures);
    put("\n");
  }
}

}  // namespace robotenis::mcu
