/* Linker script of the Cortex-M4F test image for QEMU's mps2-an386 (hw/arm/mps2.c):
 * code and constants in ZBT SSRAM1 at 0x00000000 (4 MiB); stack, data, bss, noinit in SSRAM2&3. */
ENTRY(hhv_reset_handler)

MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M   /* ZBT SSRAM1, the board's "flash" */
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M   /* ZBT SSRAM 2&3 */
}

/* The stack sits at the bottom of RAM and grows down towards 0x1FFFFFFF, so an overflow
 * runs off the end of RAM instead of into .data/.bss. (QEMU's mps2 reads zero and ignores
 * writes there rather than faulting, so start-up paints the stack and reports an overflow at
 * exit: see startup.c.) The image has no heap. */
HHV_STACK_BYTES = 16K;

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > CODE

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init)) KEEP(*(.fini))
    . = ALIGN(4);
  } > CODE

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > CODE

  .preinit_array :
  {
    __preinit_array_start = .;
    KEEP(*(.preinit_array*))
    __preinit_array_end = .;
  } > CODE
  .init_array :
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array*))
    __init_array_end = .;
  } > CODE
  .fini_array :
  {
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array*))
  } > CODE

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_bottom = .;
    . += HHV_STACK_BYTES;
    . = ALIGN(8);
    __stack_top = .;
  } > RAM

  .data : ALIGN(4)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > CODE
  __data_load_start = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  /* RAM that start-up neither loads nor zeroes (startup.c copies .data and clears .bss only):
   * what the ECU keeps over a warm reset, e.g. the UDS DTC memory (ecu_main.cpp), which carries
   * magic words to tell kept contents from power-on garbage. */
  .noinit (NOLOAD) : ALIGN(4)
  {
    __noinit_start = .;
    KEEP(*(.noinit .noinit.*))
    . = ALIGN(4);
    __noinit_end = .;
  } > RAM

}
