// Memory-mapped register access for the board support: one volatile 32-bit
// word at a fixed address. Register addresses are named constants in the
// per-peripheral headers (armv7m_regs.hpp, board/<board>/*_regs.hpp).
#pragma once

#include <cstdint>

namespace robotenis::mcu {

using Address = std::uintptr_t;

inline volatile std::uint32_t& reg32(Address address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);  // NOLINT(performance-no-int-to-ptr)
}

inline std::uint32_t read32(Address address) { return reg32(address); }
inline void write32(Address address, std::uint32_t value) { reg32(address) = value; }

/// Ends every outstanding memory access before the next instruction (after
/// a change of the FPU access rights, the vector table or an interrupt mask).
inline void data_sync_barrier() { __asm__ volatile("dsb" ::: "memory"); }
inline void instruction_sync_barrier() { __asm__ volatile("isb" ::: "memory"); }
inline void wait_for_interrupt() { __asm__ volatile("wfi" ::: "memory"); }
inline void enable_interrupts() { __asm__ volatile("cpsie i" ::: "memory"); }
inline void disable_interrupts() { __asm__ volatile("cpsid i" ::: "memory"); }

/// Masks the interrupts for its lifetime and restores the mask it found
/// (PRIMASK), so it nests inside a handler or another critical section.
class CriticalSection {
 public:
  CriticalSection() {
    __asm__ volatile("mrs %0, primask" : "=r"(primask_));
    disable_interrupts();
  }
  ~CriticalSection() { __asm__ volatile("msr primask, %0" ::"r"(primask_) : "memory"); }
  CriticalSection(const CriticalSection&) = delete;
  CriticalSection& operator=(const CriticalSection&) = delete;

 private:
  std::uint32_t primask_ = 0;
};

}  // namespace robotenis::mcu
