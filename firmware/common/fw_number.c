#include "fw_number.h"

#include <math.h>
#include <stdint.h>
#ifndef FW_NO_STRTOD
#include <errno.h>
#include <stdlib.h>
#endif

static int hexval(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static int digit(char c) { return c >= '0' && c <= '9'; }

/* [eEpP][+-]digits: the exponent, 0 if none; -1 on a bad exponent. */
static int parse_exponent(const char **pp, char mark_lo, char mark_hi, long *e)
{
    const char *p = *pp;
    *e = 0;
    if (*p != mark_lo && *p != mark_hi) return 0;
    ++p;
    int neg = 0;
    if (*p == '+' || *p == '-') neg = *p++ == '-';
    if (!digit(*p)) return -1;
    long v = 0;
    while (digit(*p)) { if (v < 100000) v = v * 10 + (*p - '0'); ++p; }
    *e = neg ? -v : v;
    *pp = p;
    return 0;
}

/* 0x h.hhh p e: at most 15 hex digits after the leading ones' first nonzero
 * fit a 64-bit mantissa exactly; ldexp is exact unless it under/overflows. */
static int parse_hex(const char *p, int neg, const char **end, double *out)
{
    uint64_t m = 0;
    long shift = 0;                  /* binary exponent from digits dropped or after the point */
    int any = 0, point = 0, sig = 0;
    for (;; ++p) {
        if (*p == '.' && !point) { point = 1; continue; }
        const int h = hexval(*p);
        if (h < 0) break;
        any = 1;
        if (sig < 15) {
            m = m * 16 + (uint64_t)h;
            if (m) ++sig;
            if (point) shift -= 4;
        } else {
            if (h) return -1;        /* more than 60 significant bits: not exact here */
            if (!point) shift += 4;
        }
    }
    if (!any) return -1;
    long e;
    if (parse_exponent(&p, 'p', 'P', &e)) return -1;
    const double v = ldexp((double)m, (int)(e + shift));
    if (!isfinite(v) || (m && v == 0.0)) return -1;
    *out = neg ? -v : v;
    *end = p;
    return 0;
}

static const double k_pow10[23] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11,
                                   1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

int fw_parse_double(const char *s, const char **end, double *out)
{
    const char *p = s;
    int neg = 0;
    if (*p == '+' || *p == '-') neg = *p++ == '-';
    if (p[0] == '0' && (p[1] == 'x' || p[1] == 'X')) return parse_hex(p + 2, neg, end, out);
    uint64_t m = 0;
    int sig = 0, any = 0, point = 0, exact = 1;
    long scale = 0;                  /* decimal exponent of the digits kept */
    for (;; ++p) {
        if (*p == '.' && !point) { point = 1; continue; }
        if (!digit(*p)) break;
        any = 1;
        const int d = *p - '0';
        if (sig < 19) {
            m = m * 10 + (uint64_t)d;
            if (m) ++sig;
            if (point) --scale;
        } else {
            if (d) exact = 0;
            if (!point) ++scale;
        }
    }
    if (!any) return -1;
    long e;
    if (parse_exponent(&p, 'e', 'E', &e)) return -1;
    e += scale;
    double v;
    if (m == 0) v = 0.0;
    else if (exact && sig <= 15 && e >= -22 && e <= 22)
        v = e >= 0 ? (double)m * k_pow10[e] : (double)m / k_pow10[-e];
    else {
#ifndef FW_NO_STRTOD
        char *stop = NULL;
        errno = 0;
        v = strtod(s, &stop);
        if (stop != p || errno == ERANGE || !isfinite(v)) return -1;
        *out = v;
        *end = p;
        return 0;
#else
        return -1;
#endif
    }
    *out = neg ? -v : v;
    *end = p;
    return 0;
}
