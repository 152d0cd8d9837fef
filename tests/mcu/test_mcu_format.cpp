// The MCU images' heap-free snprintf (platform/mcu/common/format.cpp) against
// the host C library's, on the conversions the core's error texts use
// (%s, %d, %.6g; core/status.cpp) and a few more.
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include <CppUTest/TestHarness.h>

#include "common/format.hpp"

namespace {

int mcu_format(char* buf, std::size_t size, const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  const int n = robotenis::mcu::format_v(buf, size, fmt, args);
  va_end(args);
  return n;
}

void check_g(double v) {
  char want[64];
  char got[64];
  const int nw = std::snprintf(want, sizeof want, "%.6g", v);
  const int ng = mcu_format(got, sizeof got, "%.6g", v);
  STRCMP_EQUAL(want, got);
  LONGS_EQUAL(nw, ng);
}

}  // namespace

TEST_GROUP(McuFormat){};

TEST(McuFormat, IntegersAndStringsAsTheCLibrary) {
  char want[128];
  char got[128];
  const char* fmt = "%s: segment %d: arm %u (%ld, %zu, %x, %c%%)";
  (void)std::snprintf(want, sizeof want, fmt,  // the reference text; 128 bytes hold it
                      "joint limit", -12, 3u, 1234567890L, std::size_t{42}, 0xbeefu, 'k');
  mcu_format(got, sizeof got, fmt, "joint limit", -12, 3u, 1234567890L, std::size_t{42}, 0xbeefu, 'k');
  STRCMP_EQUAL(want, got);
}

TEST(McuFormat, GeneralFloatingPointAsTheCLibrary) {
  for (double v : {0.0, 1.0, -1.5, 0.1, 1.54, 1.6231, 3.14159265358979, 150.0, 0.001234, 0.0001, 0.00001234, 123456.0,
                   1234567.0, -9.80665e-7, 2.5e12, 1e100, 999999.5, 0.5, -0.75}) {
    check_g(v);
  }
}

TEST(McuFormat, CutsAtTheBufferAndReportsTheWholeLength) {
  char got[8];
  const int n = mcu_format(got, sizeof got, "%s and %d", "twelve", 12345);
  LONGS_EQUAL(static_cast<long>(std::strlen("twelve and 12345")), n);
  STRCMP_EQUAL("twelve ", got);
}

TEST(McuFormat, PrecisionOfAString) {
  char got[16];
  mcu_format(got, sizeof got, "[%.3s]", "abcdef");
  STRCMP_EQUAL("[abc]", got);
}
