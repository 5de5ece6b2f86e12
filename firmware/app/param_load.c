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

static int read_pf(fw_pf *pf, const char *path, char *err, size_t errlen)
{
    size_t len = 0;
    snprintf(pf->path, sizeof pf->path, "%s", path);
    if (read_text(path, &len, err, errlen)) return -1;
    return fw_pf_parse(pf, path, g_text, len, err, errlen);
}

/* The base file of `extends = NAME`: NAME in the folder of path, with its suffix. */
static int base_path(const fw_pf_entry *ext, const char *path, char *out, size_t cap, char *err, size_t errlen)
{
    if (!ext->is_string || strchr(ext->str, '/')) {
        snprintf(err, errlen, "%s:%d: extends names a file of this folder (a bare word, no '/')", path, ext->line);
        return -1;
    }
    const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
    const int dir = slash ? (int)(slash - path + 1) : 0;
    const char *suffix = dot && (!slash || dot > slash) ? dot : "";
    if ((size_t)snprintf(out, cap, "%.*s%s%s", dir, path, ext->str, suffix) >= cap) {
        snprintf(err, errlen, "%s:%d: extends: path too long", path, ext->line);
        return -1;
    }
    return 0;
}

int fw_pf_load(fw_pf *pf, const char *path, char *err, size_t errlen)
{
    static fw_pf over;           /* the extending file while its base is read */
    char base[sizeof pf->path];
    if (read_pf(pf, path, err, errlen)) return -1;
    const fw_pf_entry *ext = fw_pf_find(pf, "extends");
    if (!ext) return 0;
    if (base_path(ext, path, base, sizeof base, err, errlen)) return -1;
    memcpy(&over, pf, sizeof over);
    if (read_pf(pf, base, err, errlen)) return -1;
    const fw_pf_entry *again = fw_pf_find(pf, "extends");
    if (again) {
        snprintf(err, errlen, "%s:%d: a base file extends nothing (one level)", base, again->line);
        return -1;
    }
    return fw_pf_over(pf, &over, err, errlen);
}

int fw_robot_load(const char *path, fw_model *m, char *err, size_t errlen)
{
    fw_pf *pf = fw_robot_file();
    if (fw_pf_load(pf, path, err, errlen)) return -1;
    return fw_robot_from_pf(pf, m, err, errlen);
}
