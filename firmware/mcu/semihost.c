#include "semihost.h"

#include <stdint.h>
#include <string.h>

enum { SYS_OPEN = 0x01, SYS_WRITE0 = 0x04, SYS_WRITE = 0x05, SYS_READ = 0x06, SYS_GET_CMDLINE = 0x15,
       SYS_EXIT_EXTENDED = 0x20 };
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static int call(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

int fw_sh_open(const char *path, const char *mode)
{
    /* ISO C fopen modes in the protocol's order */
    static const char *const modes[] = {"r", "rb", "r+", "r+b", "w", "wb", "w+", "w+b", "a", "ab", "a+", "a+b"};
    int m = -1;
    for (int i = 0; i < 12; ++i)
        if (!strcmp(modes[i], mode)) m = i;
    if (m < 0) return -1;
    const uint32_t args[3] = {(uint32_t)(uintptr_t)path, (uint32_t)m, (uint32_t)strlen(path)};
    return call(SYS_OPEN, args);
}

int fw_sh_read_all(int fd, void *buf, size_t len)
{
    uint8_t *p = buf;
    while (len > 0) {
        const uint32_t args[3] = {(uint32_t)fd, (uint32_t)(uintptr_t)p, (uint32_t)len};
        const int left = call(SYS_READ, args);       /* bytes not read */
        if (left < 0 || (size_t)left > len) return -1;
        const size_t got = len - (size_t)left;
        if (got == 0) return -1;                      /* end of file: the host closed the link */
        p += got;
        len -= got;
    }
    return 0;
}

int fw_sh_write(int fd, const void *buf, size_t len)
{
    const uint32_t args[3] = {(uint32_t)fd, (uint32_t)(uintptr_t)buf, (uint32_t)len};
    return call(SYS_WRITE, args) == 0 ? 0 : -1;
}

int fw_sh_cmdline(char *buf, size_t len)
{
    uint32_t args[2] = {(uint32_t)(uintptr_t)buf, (uint32_t)len};
    return call(SYS_GET_CMDLINE, args) == 0 ? 0 : -1;
}

void fw_sh_exit(int status)
{
    const uint32_t args[2] = {ADP_STOPPED_APPLICATION_EXIT, (uint32_t)status};
    for (;;) call(SYS_EXIT_EXTENDED, args);
}

void fw_sh_puts(const char *s)
{
    call(SYS_WRITE0, s);
}
