/* Parameter and robot files from the file system (POSIX read(2) into a
 * static buffer); the parsers are platform-neutral (firmware/common). */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "param_file.h"
#include "robot_load.h"

static char g_text[FW_PF_MAX_TEXT + 1];

static int read_text(const char *path, size_t *len, char *err, size_t errlen)
{
    int fd = open(path, O_RDONLY);
    if (fd < 0) { snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno)); return -1; }
    *len = 0;
    for (;;) {
        ssize_t r = read(fd, g_text + *len, FW_PF_MAX_TEXT + 1 - *len);
        if (r < 0) { snprintf(err, errlen, "%s: cannot read: %s", path, strerror(errno)); close(fd); return -1; }
        if (r == 0) break;
        *len += (size_t)r;
        if (*len > FW_PF_MAX_TEXT) { snprintf(err, errlen, "%s: file too large", path); close(fd); return -1; }
    }
    close(fd);
    return 0;
}

int fw_pf_load(fw_pf *pf, const char *path, char *err, size_t errlen)
{
    size_t len = 0;
    snprintf(pf->path, sizeof pf->path, "%s", path);
    if (read_text(path, &len, err, errlen)) return -1;
    return fw_pf_parse(pf, path, g_text, len, err, errlen);
}

int fw_robot_load(const char *path, fw_model *m, char *err, size_t errlen)
{
    size_t len = 0;
    if (read_text(path, &len, err, errlen)) return -1;
    return fw_robot_parse(path, g_text, len, m, err, errlen);
}
