// The C library's snprintf and vsnprintf in the MCU images, replaced by the
// heap-free formatter (format.hpp): linked before the C library, they keep
// newlib-nano's formatter, and with it malloc and _sbrk, out of the image.
#include <cstdarg>
#include <cstddef>
#include <cstdio>

#include "common/format.hpp"

extern "C" int vsnprintf(char* buf, std::size_t size, const char* fmt, va_list args) {
  return robotenis::mcu::format_v(buf, size, fmt, args);
}

extern "C" int snprintf(char* buf, std::size_t size, const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  const int n = robotenis::mcu::format_v(buf, size, fmt, args);
  va_end(args);
  return n;
}
