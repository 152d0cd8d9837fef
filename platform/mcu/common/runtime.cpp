#include "common/runtime.hpp"

#include <cstring>

#include "common/armv7m_regs.hpp"
#include "common/console.hpp"
#include "common/mmio.hpp"

// Symbols of the linker script (board/<board>/*.ld).
extern "C" {
extern std::uint32_t _sidata[];  // load address of .data (in the code memory)
extern std::uint32_t _sdata[];
extern std::uint32_t _edata[];
extern std::uint32_t _sbss[];
extern std::uint32_t _ebss[];
extern std::uint32_t _stack_bottom[];
extern std::uint32_t _stack_top[];
using InitFunction = void (*)();
extern InitFunction __preinit_array_start[];
extern InitFunction __preinit_array_end[];
extern InitFunction __init_array_start[];
extern InitFunction __init_array_end[];
}

namespace robotenis::mcu {
namespace {

/// [bytes] Left unpainted below the reset handler's own frame.
constexpr std::uintptr_t kPaintMargin_bytes = 64;

FaultAction g_fault_action = nullptr;

/// Elements of type T between two linker symbols. The symbols are distinct
/// objects to the compiler, so they are compared as addresses.
template <typename T>
std::size_t count_between(const T* begin, const T* end) {
  return (reinterpret_cast<std::uintptr_t>(end) - reinterpret_cast<std::uintptr_t>(begin)) / sizeof(T);
}

// Before the first floating-point instruction: the core resets with the FPU
// off, and any FP instruction before this is a UsageFault.
__attribute__((noinline)) void enable_fpu() {
  write32(armv7m::kScbCpacr, read32(armv7m::kScbCpacr) | armv7m::kCpacrFpuFullAccess);
  data_sync_barrier();
  instruction_sync_barrier();
}

__attribute__((noinline)) void init_memory() {
  const std::size_t data_words = count_between(_sdata, _edata);
  for (std::size_t i = 0; i < data_words; ++i) {
    _sdata[i] = _sidata[i];
  }
  const std::size_t bss_words = count_between(_sbss, _ebss);
  for (std::size_t i = 0; i < bss_words; ++i) {
    _sbss[i] = 0;
  }
}

}  // namespace

__attribute__((noinline)) void repaint_stack() {
  std::uintptr_t sp = 0;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  const std::size_t words =
      (sp - kPaintMargin_bytes - reinterpret_cast<std::uintptr_t>(_stack_bottom)) / sizeof(std::uint32_t);
  for (std::size_t i = 0; i < words; ++i) {
    _stack_bottom[i] = kStackPaint;
  }
}

namespace {

void run_constructors() {
  const std::size_t preinit = count_between(__preinit_array_start, __preinit_array_end);
  for (std::size_t i = 0; i < preinit; ++i) {
    __preinit_array_start[i]();
  }
  const std::size_t init = count_between(__init_array_start, __init_array_end);
  for (std::size_t i = 0; i < init; ++i) {
    __init_array_start[i]();
  }
}

void enable_configurable_faults() {
  write32(armv7m::kScbShcsr, read32(armv7m::kScbShcsr) | armv7m::kShcsrMemFaultEnable | armv7m::kShcsrBusFaultEnable |
                                 armv7m::kShcsrUsageFaultEnable);
}

}  // namespace

std::size_t stack_size_bytes() {
  return static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(_stack_top) -
                                  reinterpret_cast<std::uintptr_t>(_stack_bottom));
}

std::size_t stack_high_water_bytes() {
  const std::size_t words = count_between(_stack_bottom, _stack_top);
  std::size_t untouched = 0;
  while (untouched < words && _stack_bottom[untouched] == kStackPaint) {
    ++untouched;
  }
  return (words - untouched) * sizeof(std::uint32_t);
}

bool stack_exhausted() { return _stack_bottom[0] != kStackPaint; }

void set_fault_action(FaultAction action) { g_fault_action = action; }

/// The fault report: the drives first, then what the core says happened.
/// `frame` is the exception stack frame (r0-r3, r12, lr, pc, xpsr).
extern "C" [[noreturn]] void mcu_fault_report(const std::uint32_t* frame, std::uint32_t exception) {
  constexpr int kFramePc = 6;
  constexpr int kFrameLr = 5;
  if (g_fault_action != nullptr) {
    g_fault_action();
  }
  put("FAULT exception=");
  put_u64(exception);
  put(" pc=");
  put_hex32(frame[kFramePc]);
  put(" lr=");
  put_hex32(frame[kFrameLr]);
  put(" cfsr=");
  put_hex32(read32(armv7m::kScbCfsr));
  put(" hfsr=");
  put_hex32(read32(armv7m::kScbHfsr));
  put(" bfar=");
  put_hex32(read32(armv7m::kScbBfar));
  put("\n");
  board_exit(kExitFault);
}

}  // namespace robotenis::mcu

using namespace robotenis::mcu;

extern "C" {

[[noreturn]] void Reset_Handler() {
  enable_fpu();
  init_memory();
  repaint_stack();
  enable_configurable_faults();
  run_constructors();
  board_init();
  const int status = mcu_main();
  board_exit(static_cast<std::uint32_t>(status));
}

// Every fault lands here: pass the stack frame that was active (main or
// process stack, bit 2 of EXC_RETURN) and the exception number (IPSR).
__attribute__((naked)) void Fault_Handler() {
  __asm__ volatile(
      "tst lr, #4\n"
      "ite eq\n"
      "mrseq r0, msp\n"
      "mrsne r0, psp\n"
      "mrs r1, ipsr\n"
      "b mcu_fault_report\n");
}

// An interrupt with no handler of its own: report it and stop.
[[noreturn]] void Unexpected_Handler() {
  std::uint32_t ipsr = 0;
  __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
  put("UNEXPECTED interrupt exception=");
  put_u64(ipsr);
  put("\n");
  board_exit(kExitUnexpectedInterrupt);
}

// The run time the C++ core references, without heap or exceptions.
void* __dso_handle = nullptr;  // NOLINT(bugprone-reserved-identifier)
// Static destructors never run: the firmware does not return from main.
int __cxa_atexit(void (*)(void*), void*, void*) { return 0; }  // NOLINT
// A pure virtual called: a bug; report it as a fault.
[[noreturn]] void __cxa_pure_virtual() {  // NOLINT
  put("FAULT pure virtual call\n");
  board_exit(kExitFault);
}
}

// Virtual destructors reference the deleting operator delete; nothing is ever
// allocated, so reaching one is a bug.
void operator delete(void*) noexcept {
  put("FAULT heap release (operator delete) on an image without heap\n");
  board_exit(kExitHeapUse);
}
void operator delete(void*, std::size_t) noexcept {
  put("FAULT heap release (operator delete) on an image without heap\n");
  board_exit(kExitHeapUse);
}
