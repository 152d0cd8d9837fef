#include "common/semihosting.hpp"

namespace robotenis::mcu::semihosting {
namespace {

std::uint32_t call(std::uint32_t operation, const void* argument) {
  register std::uint32_t r0 __asm__("r0") = operation;
  register const void* r1 __asm__("r1") = argument;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

}  // namespace

void write0(const char* text) { (void)call(kSysWrite0, text); }

void exit(std::uint32_t status) {
  const std::uint32_t block[2] = {kAdpStoppedApplicationExit, status};
  (void)call(kSysExitExtended, block);
  for (;;) {
    __asm__ volatile("wfi");
  }
}

}  // namespace robotenis::mcu::semihosting
