/* The image has no heap: these stand in for the C library's allocator. They
 * live in an archive of their own, so they are linked only if something calls
 * one (the positive control, firmware/mcu/heap_probe.c, does); the image's
 * own link must show none of them (tests/mcu). A call ends the run with
 * FW_MCU_EXIT_HEAP. */
#include <stddef.h>

#include "mcu.h"
#include "semihost.h"

struct _reent;

void fw_mcu_heap_trap(const char *fn)
{
    fw_sh_puts("mcu: heap call trapped: ");
    fw_sh_puts(fn);
    fw_sh_puts("\n");
    fw_sh_exit(FW_MCU_EXIT_HEAP);
}

void *malloc(size_t n) { (void)n; fw_mcu_heap_trap("malloc"); }
void free(void *p) { (void)p; fw_mcu_heap_trap("free"); }
void *calloc(size_t n, size_t m) { (void)n; (void)m; fw_mcu_heap_trap("calloc"); }
void *realloc(void *p, size_t n) { (void)p; (void)n; fw_mcu_heap_trap("realloc"); }
void *_malloc_r(struct _reent *r, size_t n) { (void)r; (void)n; fw_mcu_heap_trap("_malloc_r"); }
void _free_r(struct _reent *r, void *p) { (void)r; (void)p; fw_mcu_heap_trap("_free_r"); }
void *_calloc_r(struct _reent *r, size_t n, size_t m) { (void)r; (void)n; (void)m; fw_mcu_heap_trap("_calloc_r"); }
void *_realloc_r(struct _reent *r, void *p, size_t n) { (void)r; (void)p; (void)n; fw_mcu_heap_trap("_realloc_r"); }
