/* The parser itself: platform-neutral (numbers by fw_number.h, no file I/O;
 * firmware/app/param_load.c reads files for the POSIX programs). */
#include "param_file.h"

#include <stdio.h>
#include <string.h>

#include "fw_number.h"

static int fail(char *err, size_t errlen, const char *path, int line, const char *why, const char *what)
{
    if (line > 0) snprintf(err, errlen, "%s:%d: %s%s%s", path, line, why, what ? ": " : "", what ? what : "");
    else snprintf(err, errlen, "%s: %s%s%s", path, why, what ? ": " : "", what ? what : "");
    return -1;
}

static const char *skip_ws(const char *p, const char *end)
{
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
    return p;
}

static int is_word_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           c == '_' || c == '-' || c == '.' || c == '/';
}

/* One number token: the parser must consume all of it and give a finite value. */
static int parse_number(const char **pp, const char *end, double *out)
{
    char tok[64];
    const char *p = *pp;
    size_t k = 0;
    while (p < end && k + 1 < sizeof tok && *p != ',' && *p != ']' && *p != ' ' && *p != '\t' &&
           *p != '#' && *p != '\r')
        tok[k++] = *p++;
    tok[k] = '\0';
    if (k == 0) return -1;
    const char *stop = NULL;
    double v = 0.0;
    if (fw_parse_double(tok, &stop, &v) || *stop != '\0') return -1;
    *out = v;
    *pp = p;
    return 0;
}

static int parse_line(fw_pf *pf, const char *p, const char *end, int line, char *err, size_t errlen)
{
    p = skip_ws(p, end);
    if (p == end || *p == '#') return 0;
    const char *k0 = p;
    while (p < end && (is_word_char(*p) && *p != '/')) ++p;
    size_t klen = (size_t)(p - k0);
    if (klen == 0) return fail(err, errlen, pf->path, line, "expected a key", NULL);
    if (klen >= FW_PF_KEY_LEN) return fail(err, errlen, pf->path, line, "key too long", NULL);
    char key[FW_PF_KEY_LEN];
    memcpy(key, k0, klen);
    key[klen] = '\0';
    p = skip_ws(p, end);
    if (p == end || *p != '=') return fail(err, errlen, pf->path, line, "expected '=' after", key);
    p = skip_ws(p + 1, end);
    for (int i = 0; i < pf->count; ++i)
        if (strcmp(pf->e[i].key, key) == 0) return fail(err, errlen, pf->path, line, "duplicate key", key);
    if (pf->count == FW_PF_MAX_ENTRIES) return fail(err, errlen, pf->path, line, "too many keys", NULL);
    fw_pf_entry *e = &pf->e[pf->count];
    memset(e, 0, sizeof(*e));
    memcpy(e->key, key, klen + 1);
    e->line = line;
    if (p < end && *p == '[') {
        e->is_vector = 1;
        p = skip_ws(p + 1, end);
        while (p < end && *p != ']') {
            if (e->count == FW_PF_MAX_VALUES) return fail(err, errlen, pf->path, line, "too many values for", key);
            if (parse_number(&p, end, &e->v[e->count]) != 0)
                return fail(err, errlen, pf->path, line, "bad number in", key);
            e->count++;
            p = skip_ws(p, end);
            if (p < end && *p == ',') p = skip_ws(p + 1, end);
            else if (p < end && *p != ']') return fail(err, errlen, pf->path, line, "expected ',' or ']' in", key);
        }
        if (p == end) return fail(err, errlen, pf->path, line, "missing ']' for", key);
        p = skip_ws(p + 1, end);
    } else if (p < end && ((*p >= '0' && *p <= '9') || *p == '-' || *p == '+' || *p == '.')) {
        if (parse_number(&p, end, &e->v[0]) != 0) return fail(err, errlen, pf->path, line, "bad number for", key);
        e->count = 1;
        p = skip_ws(p, end);
    } else {
        const char *w0 = p;
        while (p < end && is_word_char(*p)) ++p;
        size_t wlen = (size_t)(p - w0);
        if (wlen == 0) return fail(err, errlen, pf->path, line, "missing value for", key);
        if (wlen >= FW_PF_STR_LEN) return fail(err, errlen, pf->path, line, "value too long for", key);
        memcpy(e->str, w0, wlen);
        e->str[wlen] = '\0';
        e->is_string = 1;
        p = skip_ws(p, end);
    }
    if (p < end && *p != '#') return fail(err, errlen, pf->path, line, "unexpected text after the value of", key);
    pf->count++;
    return 0;
}

int fw_pf_parse(fw_pf *pf, const char *path, const char *text, size_t len, char *err, size_t errlen)
{
    pf->count = 0;
    snprintf(pf->path, sizeof pf->path, "%s", path);
    const char *p = text, *end = text + len;
    int line = 1;
    while (p < end) {
        const char *eol = memchr(p, '\n', (size_t)(end - p));
        if (!eol) eol = end;
        if (memchr(p, '\0', (size_t)(eol - p))) return fail(err, errlen, pf->path, line, "NUL byte in text", NULL);
        if (parse_line(pf, p, eol, line, err, errlen) != 0) return -1;
        p = eol + 1;
        ++line;
    }
    return 0;
}

int fw_pf_over(fw_pf *base, const fw_pf *over, char *err, size_t errlen)
{
    for (int i = 0; i < over->count; ++i) {
        const fw_pf_entry *o = &over->e[i];
        if (!strcmp(o->key, "extends")) continue;
        int j = 0;
        while (j < base->count && strcmp(base->e[j].key, o->key)) ++j;
        if (j == base->count) {
            if (base->count >= FW_PF_MAX_ENTRIES) return fail(err, errlen, over->path, o->line, "too many keys with its base file", NULL);
            ++base->count;
        }
        base->e[j] = *o;
    }
    snprintf(base->path, sizeof base->path, "%s", over->path);
    return 0;
}

const fw_pf_entry *fw_pf_find(fw_pf *pf, const char *key)
{
    for (int i = 0; i < pf->count; ++i)
        if (strcmp(pf->e[i].key, key) == 0) {
            pf->e[i].used = 1;
            return &pf->e[i];
        }
    return NULL;
}

int fw_pf_number(fw_pf *pf, const char *key, double *out, char *err, size_t errlen)
{
    const fw_pf_entry *e = fw_pf_find(pf, key);
    if (!e) return fail(err, errlen, pf->path, 0, "missing key", key);
    if (e->is_string || e->is_vector || e->count != 1)
        return fail(err, errlen, pf->path, e->line, "expected one number for", key);
    *out = e->v[0];
    return 0;
}

int fw_pf_vector(fw_pf *pf, const char *key, int n, double *out, char *err, size_t errlen)
{
    const fw_pf_entry *e = fw_pf_find(pf, key);
    if (!e) return fail(err, errlen, pf->path, 0, "missing key", key);
    if (e->is_string || e->count != n) {
        char what[96];
        snprintf(what, sizeof what, "%s (expected %d numbers, got %d)", key, n, e->is_string ? 0 : e->count);
        return fail(err, errlen, pf->path, e->line, "wrong length", what);
    }
    memcpy(out, e->v, sizeof(double) * (size_t)n);
    return 0;
}

int fw_pf_string(fw_pf *pf, const char *key, char *out, size_t outlen, char *err, size_t errlen)
{
    const fw_pf_entry *e = fw_pf_find(pf, key);
    if (!e) return fail(err, errlen, pf->path, 0, "missing key", key);
    if (!e->is_string) return fail(err, errlen, pf->path, e->line, "expected a word for", key);
    snprintf(out, outlen, "%s", e->str);
    return 0;
}

int fw_pf_check_all_used(const fw_pf *pf, char *err, size_t errlen)
{
    for (int i = 0; i < pf->count; ++i)
        if (!pf->e[i].used) return fail(err, errlen, pf->path, pf->e[i].line, "unknown key", pf->e[i].key);
    return 0;
}
