/* mps2-an500 (Cortex-M7): everything in the 4 MiB ZBT SRAM at 0, where the
 * core fetches its vector table; QEMU's -kernel loads the ELF in place, so
 * nothing is copied at reset. */
MEMORY { RAM (rwx) : ORIGIN = 0x00000000, LENGTH = 4M }
ENTRY(reset_handler)
SECTIONS
{
    .text : { KEEP(*(.vectors)) *(.text*) *(.rodata*) } > RAM
    .ARM.exidx : { *(.ARM.exidx*) } > RAM
    .data : { *(.data*) } > RAM
    .bss (NOLOAD) : { . = ALIGN(4); __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(4); __bss_end__ = .; } > RAM
    __stack_top__ = ORIGIN(RAM) + LENGTH(RAM);
}
