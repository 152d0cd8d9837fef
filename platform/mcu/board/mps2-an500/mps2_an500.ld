/* Linker script of the MCU images on QEMU's mps2-an500 (AN500: Cortex-M7).
 * CODE (the ZBT SSRAM1 at 0x0, where the core fetches the vector table) plays
 * the part of flash: code, constants and the initial values of .data, loaded
 * there by QEMU from the ELF's load addresses. RAM (the SSRAM at 0x20000000)
 * holds .data, .bss and the main stack. No heap section: nothing allocates. */
ENTRY(Reset_Handler)

MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The main stack, painted at reset and checked at the end of a run. */
STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 8K;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > CODE

  .text : ALIGN(4)
  {
    *(.text .text.*)
    *(.glue_7) *(.glue_7t) *(.vfp11_veneer) *(.v4_bx)
  } > CODE

  .rodata : ALIGN(8)
  {
    *(.rodata .rodata.*)
  } > CODE

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > CODE

  .preinit_array : { __preinit_array_start = .; KEEP(*(.preinit_array*)) __preinit_array_end = .; } > CODE
  .init_array : { __init_array_start = .; KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array*)) __init_array_end = .; } > CODE

  /* Recorded data an image replays (golden vectors): counted apart from the firmware's own flash. */
  .replay_data : ALIGN(8) { *(.replay_data .replay_data.*) } > CODE

  _sidata = LOADADDR(.data);
  .data : ALIGN(8)
  {
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(8);
    _edata = .;
  } > RAM AT > CODE

  .bss (NOLOAD) : ALIGN(8)
  {
    _sbss = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    _ebss = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    _stack_bottom = .;
    . += STACK_SIZE;
    _stack_top = .;
  } > RAM

  /DISCARD/ : { *(.note.GNU-stack) }
}
