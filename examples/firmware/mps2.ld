/* Linker script for the firmware images, on the memory map of the ARM MPS2
   boards that QEMU models (mps2-an386: Cortex-M4, mps2-an500: Cortex-M7):
   code memory at 0x00000000, data RAM at 0x20000000. The lengths are those
   of a typical 168 MHz Cortex-M4 part (1 MiB flash, 128 KiB RAM), smaller
   than the boards', so an image that links here fits such a part. */

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 1024K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

/* Main stack, reserved at the top of RAM; the link fails if data, bss and
   (for semihosting images) the heap floor do not leave this much. */
__stack_size = DEFINED(__stack_size) ? __stack_size : 8K;

ENTRY(Reset_Handler)

SECTIONS
{
  .text :
  {
    KEEP(*(.isr_vector))          /* must be first: the core reads SP and PC from 0x0 */
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init))
    KEEP(*(.fini))
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array*)); PROVIDE_HIDDEN(__preinit_array_end = .); } > FLASH
  .init_array :
  {
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array*))
    PROVIDE_HIDDEN(__init_array_end = .);
  } > FLASH
  .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(.fini_array*)); PROVIDE_HIDDEN(__fini_array_end = .); } > FLASH

  .data :
  {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > RAM

  /* newlib's _sbrk (semihosting images only) grows the heap from here. */
  PROVIDE(end = __bss_end);
  PROVIDE(_end = __bss_end);

  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
  __stack_limit = __stack_top - __stack_size;
  ASSERT(__bss_end <= __stack_limit, "RAM overflow: data + bss leave less than __stack_size for the stack")
}
