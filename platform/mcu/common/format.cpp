// The formatter behind the MCU images' snprintf and vsnprintf (libc_format.cpp).
// Supported: %s %c %d %i %u %x %X %% with the length
// modifiers hh h l ll z j t and a precision; floating point (%f %e %g) is
// written the way %g writes it, with the precision as significant digits
// (default 6). Flags and field widths are accepted and ignored.
#include <cmath>
#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "common/format.hpp"

namespace robotenis::mcu {
namespace {

constexpr int kDefaultSignificant = 6;
constexpr int kMaxSignificant = 17;
constexpr int kMaxDigits = 24;
constexpr unsigned kDecimal = 10;
constexpr unsigned kHex = 16;
constexpr int kFixedMinExponent = -4;  // %g: below 1e-4 scientific notation
constexpr int kDigitsBeforeLetters = 10;
constexpr int kTwoDigitExponent = 10;

class Out {
 public:
  Out(char* buf, std::size_t size) : buf_(buf), size_(size) {}
  void put(char c) {
    if (n_ + 1 < size_) {
      buf_[n_] = c;
    }
    ++n_;
  }
  void put(const char* s, int precision) {
    for (int i = 0; s[i] != '\0' && (precision < 0 || i < precision); ++i) {
      put(s[i]);
    }
  }
  int finish() {
    if (size_ > 0) {
      buf_[n_ < size_ ? n_ : size_ - 1] = '\0';
    }
    return static_cast<int>(n_);
  }

 private:
  char* buf_;
  std::size_t size_;
  std::size_t n_ = 0;
};

void put_unsigned(Out& out, std::uint64_t v, unsigned base, bool upper) {
  char digits[kMaxDigits];
  int n = 0;
  do {
    const auto d = static_cast<int>(v % base);
    digits[n++] =
        static_cast<char>(d < kDigitsBeforeLetters ? '0' + d : (upper ? 'A' : 'a') + d - kDigitsBeforeLetters);
    v /= base;
  } while (v != 0 && n < kMaxDigits);
  while (n > 0) {
    out.put(digits[--n]);
  }
}

void put_signed(Out& out, std::int64_t v) {
  if (v < 0) {
    out.put('-');
    put_unsigned(out, static_cast<std::uint64_t>(-(v + 1)) + 1, kDecimal, false);
  } else {
    put_unsigned(out, static_cast<std::uint64_t>(v), kDecimal, false);
  }
}

/// `digits` significant digits of |v| (v > 0) and its decimal exponent.
std::uint64_t significand(double v, int digits, int& exponent) {
  exponent = static_cast<int>(std::floor(std::log10(v)));
  auto m = static_cast<std::uint64_t>(std::llround(v * std::pow(10.0, digits - 1 - exponent)));
  if (m >= static_cast<std::uint64_t>(std::llround(std::pow(10.0, digits)))) {  // rounded up to 10^digits
    m /= kDecimal;
    ++exponent;
  }
  return m;
}

/// The `digits` digits of m with a point after `int_digits` of them (0: a
/// leading "0." and `leading_zeros` zeros), trailing zeros of the fraction dropped.
void put_digits(Out& out, std::uint64_t m, int digits, int int_digits, int leading_zeros = 0) {
  char d[kMaxDigits] = {};
  for (int i = digits - 1; i >= 0; --i, m /= kDecimal) {
    d[i] = static_cast<char>('0' + static_cast<int>(m % kDecimal));
  }
  int last = digits;
  while (last > int_digits && last > 1 && d[last - 1] == '0') {
    --last;
  }
  if (int_digits == 0) {
    out.put('0');
  }
  for (int i = 0; i < int_digits; ++i) {
    out.put(i < digits ? d[i] : '0');
  }
  if (last > int_digits) {
    out.put('.');
    for (int i = 0; i < leading_zeros; ++i) {
      out.put('0');
    }
    for (int i = int_digits; i < last; ++i) {
      out.put(d[i]);
    }
  }
}

void put_double(Out& out, double v, int precision) {
  if (std::isnan(v)) {
    out.put("nan", -1);
    return;
  }
  if (std::signbit(v)) {
    out.put('-');
    v = -v;
  }
  if (std::isinf(v)) {
    out.put("inf", -1);
    return;
  }
  const int digits = precision < 0 ? kDefaultSignificant : (precision == 0 ? 1 : std::min(precision, kMaxSignificant));
  if (v == 0.0) {
    out.put('0');
    return;
  }
  int exponent = 0;
  const std::uint64_t m = significand(v, digits, exponent);
  if (exponent < kFixedMinExponent || exponent >= digits) {
    put_digits(out, m, digits, 1);
    out.put('e');
    out.put(exponent < 0 ? '-' : '+');
    if (exponent > -kTwoDigitExponent && exponent < kTwoDigitExponent) {
      out.put('0');  // at least two exponent digits, as the C library writes them
    }
    put_unsigned(out, static_cast<std::uint64_t>(exponent < 0 ? -exponent : exponent), kDecimal, false);
  } else if (exponent < 0) {
    put_digits(out, m, digits, 0, -1 - exponent);
  } else {
    put_digits(out, m, digits, exponent + 1);
  }
}

enum class Length { kInt, kLong, kLongLong, kSize };

struct Spec {
  int precision = -1;
  Length length = Length::kInt;
  char conversion = '\0';
};

const char* parse_spec(const char* f, Spec& spec) {
  while (*f == '-' || *f == '+' || *f == ' ' || *f == '#' || *f == '0' || (*f >= '1' && *f <= '9')) {
    ++f;  // flags and width: accepted, ignored
  }
  if (*f == '.') {
    spec.precision = 0;
    for (++f; *f >= '0' && *f <= '9'; ++f) {
      spec.precision = spec.precision * static_cast<int>(kDecimal) + (*f - '0');
    }
  }
  for (; *f == 'h' || *f == 'l' || *f == 'z' || *f == 'j' || *f == 't'; ++f) {
    if (*f == 'l') {
      spec.length = spec.length == Length::kLong ? Length::kLongLong : Length::kLong;
    } else if (*f != 'h') {
      spec.length = Length::kSize;
    }
  }
  spec.conversion = *f;
  return *f == '\0' ? f : f + 1;
}

std::int64_t signed_arg(va_list& args, Length length) {
  switch (length) {
    case Length::kLong: return va_arg(args, long);
    case Length::kLongLong: return va_arg(args, long long);
    case Length::kSize: return static_cast<std::int64_t>(va_arg(args, std::ptrdiff_t));
    default: return va_arg(args, int);
  }
}

std::uint64_t unsigned_arg(va_list& args, Length length) {
  switch (length) {
    case Length::kLong: return va_arg(args, unsigned long);
    case Length::kLongLong: return va_arg(args, unsigned long long);
    case Length::kSize: return va_arg(args, std::size_t);
    default: return va_arg(args, unsigned);
  }
}

void convert(Out& out, const Spec& spec, va_list& args) {
  switch (spec.conversion) {
    case 'd':
    case 'i': put_signed(out, signed_arg(args, spec.length)); break;
    case 'u': put_unsigned(out, unsigned_arg(args, spec.length), kDecimal, false); break;
    case 'x':
    case 'X': put_unsigned(out, unsigned_arg(args, spec.length), kHex, spec.conversion == 'X'); break;
    case 'c': out.put(static_cast<char>(va_arg(args, int))); break;
    case 's': {
      const char* s = va_arg(args, const char*);
      out.put(s != nullptr ? s : "(null)", spec.precision);
      break;
    }
    case 'f':
    case 'e':
    case 'g': put_double(out, va_arg(args, double), spec.precision); break;
    case '%': out.put('%'); break;
    default: break;
  }
}

}  // namespace

int format_v(char* buf, std::size_t size, const char* fmt, va_list args) {
  Out out(buf, size);
  va_list ap;
  va_copy(ap, args);
  while (*fmt != '\0') {
    if (*fmt != '%') {
      out.put(*fmt++);
      continue;
    }
    Spec spec;
    fmt = parse_spec(fmt + 1, spec);
    convert(out, spec, ap);
  }
  va_end(ap);
  return out.finish();
}

}  // namespace robotenis::mcu
