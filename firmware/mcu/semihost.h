/* ARM semihosting (the debugger's channel; QEMU serves it with
 * -semihosting-config enable=on,target=native): files on the host, the
 * command line, exit with a status. Each call traps to the host. */
#ifndef FW_SEMIHOST_H
#define FW_SEMIHOST_H

#include <stddef.h>

/* Opens a host file (mode as fopen's "rb", "wb"); a handle, or -1. */
int fw_sh_open(const char *path, const char *mode);
/* Reads exactly len bytes (blocking on a pipe); 0, or -1 at end of file. */
int fw_sh_read_all(int fd, void *buf, size_t len);
/* Writes len bytes; 0 or -1. */
int fw_sh_write(int fd, const void *buf, size_t len);
/* The command line QEMU was given with -semihosting-config arg=...; 0 or -1. */
int fw_sh_cmdline(char *buf, size_t len);
/* Ends the emulation with the status (0 success). */
void fw_sh_exit(int status) __attribute__((noreturn));
/* One line to the host's stderr (console). */
void fw_sh_puts(const char *s);

#endif
