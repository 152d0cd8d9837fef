// The ARMv7-M vector table (Architecture Reference Manual B1.5.3): the initial
// main stack pointer, then one handler per exception number from 1 (reset) on:
// the 15 system exceptions, then the board's external interrupts from 16. Every
// board builds its table with make_vector_table() - reset, the fault handler on
// NMI and the four faults, PendSV, every other entry `unexpected` - and sets
// its own interrupts on it, then places it in .isr_vector:
//
//   constexpr auto make_table() {
//     auto t = make_vector_table<kIrqCount>(_stack_top, Reset_Handler, Fault_Handler, PendSV_Handler,
//     Unexpected_Handler); set_irq(t, kIrqTimer0, &Timer0_Handler); return t;
//   }
//   __attribute__((section(".isr_vector"), used)) const auto g_vector_table = make_table();
#pragma once

#include <cstddef>
#include <cstdint>

namespace robotenis::mcu {

using Vector = void (*)();

inline constexpr std::size_t kResetException = 1;
inline constexpr std::size_t kNmiException = 2;
inline constexpr std::size_t kHardFaultException = 3;
inline constexpr std::size_t kMemManageException = 4;
inline constexpr std::size_t kBusFaultException = 5;
inline constexpr std::size_t kUsageFaultException = 6;
inline constexpr std::size_t kPendSvException = 14;
inline constexpr std::size_t kFirstIrqException = 16;

template <std::size_t IrqCount>
struct VectorTable {
  static constexpr std::size_t kExceptionCount = kFirstIrqException + IrqCount;
  std::uint32_t* initial_sp;
  Vector handler[kExceptionCount - 1];  // handler[n - 1] serves exception n
};

template <std::size_t IrqCount>
constexpr void set_exception(VectorTable<IrqCount>& t, std::size_t exception, Vector handler) {
  t.handler[exception - 1] = handler;
}

/// External interrupt `irq` (0-based, exception 16 + irq).
template <std::size_t IrqCount>
constexpr void set_irq(VectorTable<IrqCount>& t, std::size_t irq, Vector handler) {
  set_exception(t, kFirstIrqException + irq, handler);
}

template <std::size_t IrqCount>
constexpr VectorTable<IrqCount> make_vector_table(std::uint32_t* stack_top, Vector reset, Vector fault, Vector pendsv,
                                                  Vector unexpected) {
  VectorTable<IrqCount> t{stack_top, {}};
  for (Vector& v : t.handler) v = unexpected;
  set_exception(t, kResetException, reset);
  for (std::size_t f :
       {kNmiException, kHardFaultException, kMemManageException, kBusFaultException, kUsageFaultException}) {
    set_exception(t, f, fault);
  }
  set_exception(t, kPendSvException, pendsv);
  return t;
}

}  // namespace robotenis::mcu
