/* MPS2 AN500 (Cortex-M7): code in ZBT SSRAM1 at 0 (the image's "flash"),
 * data and stack in ZBT SSRAM2/3 at 0x20000000. Sizes of a mid-range M7 part
 * (1 MiB flash, 512 KiB RAM) rather than the board's 4 MiB each, so the link
 * fails where a real part would. The stack sits below the top of RAM and is
 * painted at reset for the high-water mark. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 1024K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 512K
}

STACK_SIZE = 16K;
ENTRY(fw_mcu_reset)

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text*)
        *(.rodata*)
        . = ALIGN(8);
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    .data : ALIGN(8)
    {
        __data_start = .;
        *(.data*)
        . = ALIGN(8);
        __data_end = .;
    } > RAM AT > FLASH
    __data_load = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(8)
    {
        __bss_start = .;
        *(.bss*)
        *(COMMON)
        . = ALIGN(8);
        __bss_end = .;
    } > RAM

    .stack (NOLOAD) : ALIGN(8)
    {
        __stack_bottom = .;
        . += STACK_SIZE;
        __stack_top = .;
    } > RAM

    /* No heap: nothing between the stack and the end of RAM is handed out. */
    /DISCARD/ : { *(.ARM.attributes) }
}
