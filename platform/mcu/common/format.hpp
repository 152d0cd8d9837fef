// printf-style formatting without heap, for the MCU images: the C library's
// (newlib-nano) formatter links malloc, realloc and _sbrk, which an image
// without a heap must not carry, so the images' snprintf and vsnprintf
// (libc_format.cpp) are this. The core formats only its error texts with
// them (core/status.cpp). See format.cpp for the conversions supported.
#pragma once

#include <cstdarg>
#include <cstddef>

namespace robotenis::mcu {

/// vsnprintf: writes at most size - 1 characters and a terminating zero;
/// returns the length the whole text would have.
int format_v(char* buf, std::size_t size, const char* fmt, va_list args);

}  // namespace robotenis::mcu
