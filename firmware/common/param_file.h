/* Reader of the project's parameter format (robot files in host/robots and
 * firmware config files): `key = number`, `key = [n1, n2, ...]` or
 * `key = word`, `#` comments. Static storage, no heap: runs once at init. */
#ifndef FW_PARAM_FILE_H
#define FW_PARAM_FILE_H

#include <stddef.h>

#define FW_PF_MAX_ENTRIES 160
#define FW_PF_MAX_VALUES 49
#define FW_PF_KEY_LEN 48
#define FW_PF_STR_LEN 64
#define FW_PF_MAX_TEXT 65536

typedef struct {
    char key[FW_PF_KEY_LEN];
    int is_string;
    char str[FW_PF_STR_LEN];
    int count;                        /* numbers held (1 for a scalar) */
    int is_vector;
    double v[FW_PF_MAX_VALUES];
    int line;
    int used;                         /* read by a loader: unread keys are errors */
} fw_pf_entry;

typedef struct {
    char path[256];
    int count;
    fw_pf_entry e[FW_PF_MAX_ENTRIES];
} fw_pf;

/* Parse text; on error returns -1 with "path:line: reason" in err. */
int fw_pf_parse(fw_pf *pf, const char *path, const char *text, size_t len, char *err, size_t errlen);
/* Read and parse a file (read(2) into a static buffer). A file with
 * `extends = NAME` starts from the sibling file NAME (same suffix), whose keys
 * its own replace; one level: the base extends nothing. */
int fw_pf_load(fw_pf *pf, const char *path, char *err, size_t errlen);
/* over's keys (but `extends`) replace or join base's; base takes over's path.
 * Inherited keys keep their line numbers in the base file. */
int fw_pf_over(fw_pf *base, const fw_pf *over, char *err, size_t errlen);

const fw_pf_entry *fw_pf_find(fw_pf *pf, const char *key);   /* marks it used */
/* Typed getters: 0 on success, -1 with a message naming the key otherwise. */
int fw_pf_number(fw_pf *pf, const char *key, double *out, char *err, size_t errlen);
int fw_pf_vector(fw_pf *pf, const char *key, int n, double *out, char *err, size_t errlen);
int fw_pf_string(fw_pf *pf, const char *key, char *out, size_t outlen, char *err, size_t errlen);
/* -1 naming the first key no loader read (a typo, or a key for another robot). */
int fw_pf_check_all_used(const fw_pf *pf, char *err, size_t errlen);

#endif
