/* Linker script of the MCU images on the NUCLEO-H743ZI (STM32H743ZI, RM0433 memory map).
 * FLASH (bank 1 and 2, 2 MB at 0x08000000, where the core boots): the vector
 * table, code, constants and the initial values of .data.
 * DTCM (128 KB at 0x20000000, zero wait states, never cached): .data, .bss
 * and the main stack, everything the tick touches.
 * AXI SRAM (512 KB at 0x24000000, through the D-cache): .axisram, for bulk
 * data that is not on the tick's path (nothing placed there yet).
 * No heap section: nothing allocates. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH  (rx)  : ORIGIN = 0x08000000, LENGTH = 2048K
  DTCM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  AXISRAM (rwx) : ORIGIN = 0x24000000, LENGTH = 512K
}

STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 8K;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text : ALIGN(4)
  {
    *(.text .text.*)
    *(.glue_7) *(.glue_7t) *(.vfp11_veneer) *(.v4_bx)
  } > FLASH

  .rodata : ALIGN(8)
  {
    *(.rodata .rodata.*)
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH

  .preinit_array : { __preinit_array_start = .; KEEP(*(.preinit_array*)) __preinit_array_end = .; } > FLASH
  .init_array : { __init_array_start = .; KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array*)) __init_array_end = .; } > FLASH

  /* Recorded data an image replays (golden vectors): counted apart from the firmware's own flash. */
  .replay_data : ALIGN(8) { *(.replay_data .replay_data.*) } > FLASH

  _sidata = LOADADDR(.data);
  .data : ALIGN(8)
  {
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(8);
    _edata = .;
  } > DTCM AT > FLASH

  .bss (NOLOAD) : ALIGN(8)
  {
    _sbss = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    _ebss = .;
  } > DTCM

  .stack (NOLOAD) : ALIGN(8)
  {
    _stack_bottom = .;
    . += STACK_SIZE;
    _stack_top = .;
  } > DTCM

  /* Not zeroed or initialised at reset: whoever places data here sets it up. */
  .axisram (NOLOAD) : ALIGN(32) { *(.axisram .axisram.*) } > AXISRAM

  /DISCARD/ : { *(.note.GNU-stack) }
}
