/* snprintf for the image: newlib's links its allocator (even for "%d"), so
 * the image brings this small one. It serves the messages of the shared
 * configuration code: %s %c %d %i %u %x with l/ll/z, width, '-' and '.prec',
 * and %f %g %e of finite numbers to about 9 significant digits (messages,
 * not data: the data path never formats numbers). */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

typedef struct { char *buf; size_t cap, len; } out_t;

static void put(out_t *o, char c)
{
    if (o->len + 1 < o->cap) o->buf[o->len] = c;
    o->len++;
}

static void put_str(out_t *o, const char *s, size_t n, int width, int left)
{
    int pad = width > (int)n ? width - (int)n : 0;
    if (!left) while (pad-- > 0) put(o, ' ');
    for (size_t i = 0; i < n; ++i) put(o, s[i]);
    if (left) while (pad-- > 0) put(o, ' ');
}

static size_t utoa_base(char *tmp, unsigned long long v, unsigned base)
{
    size_t n = 0;
    do { tmp[n++] = "0123456789abcdef"[v % base]; v /= base; } while (v);
    for (size_t i = 0; i < n / 2; ++i) { char t = tmp[i]; tmp[i] = tmp[n - 1 - i]; tmp[n - 1 - i] = t; }
    return n;
}

/* Fixed point with prec digits after the point (prec <= 9). */
static size_t fixed(char *tmp, double v, int prec)
{
    size_t n = 0;
    if (v < 0) { tmp[n++] = '-'; v = -v; }
    double scale = 1.0;
    for (int i = 0; i < prec; ++i) scale *= 10.0;
    const double r = floor(v * scale + 0.5);
    const unsigned long long ip = (unsigned long long)(r / scale);
    unsigned long long fp = (unsigned long long)(r - (double)ip * scale);
    n += utoa_base(tmp + n, ip, 10);
    if (prec > 0) {
        tmp[n++] = '.';
        char f[16];
        for (int i = prec - 1; i >= 0; --i) { f[i] = (char)('0' + fp % 10); fp /= 10; }
        memcpy(tmp + n, f, (size_t)prec);
        n += (size_t)prec;
    }
    return n;
}

static size_t fmt_double(char *tmp, double v, char conv, int prec)
{
    if (isnan(v)) { memcpy(tmp, "nan", 3); return 3; }
    if (isinf(v)) { if (v < 0) { memcpy(tmp, "-inf", 4); return 4; } memcpy(tmp, "inf", 3); return 3; }
    if (prec < 0) prec = 6;
    if (prec > 9) prec = 9;
    const double a = fabs(v);
    if (conv == 'f' && a < 1e18) return fixed(tmp, v, prec);
    int e = a > 0 ? (int)floor(log10(a)) : 0;
    if (conv == 'g' && e >= -4 && e < (prec ? prec : 1) && a < 1e18) {
        size_t n = fixed(tmp, v, prec - 1 - e > 0 ? prec - 1 - e : 0);
        if (memchr(tmp, '.', n)) { while (tmp[n - 1] == '0') --n; if (tmp[n - 1] == '.') --n; }
        return n;
    }
    size_t n = fixed(tmp, v / pow(10.0, e), conv == 'g' ? (prec > 1 ? prec - 1 : 0) : prec);
    if (conv == 'g' && memchr(tmp, '.', n)) { while (tmp[n - 1] == '0') --n; if (tmp[n - 1] == '.') --n; }
    tmp[n++] = 'e';
    tmp[n++] = e < 0 ? '-' : '+';
    if (e < 0) e = -e;
    if (e < 10) tmp[n++] = '0';
    n += utoa_base(tmp + n, (unsigned long long)e, 10);
    return n;
}

int vsnprintf(char *buf, size_t cap, const char *f, va_list ap)
{
    out_t o = {buf, cap, 0};
    char tmp[64];
    for (; *f; ++f) {
        if (*f != '%') { put(&o, *f); continue; }
        ++f;
        int left = 0, width = 0, prec = -1, lng = 0;
        while (*f == '-' || *f == '+' || *f == ' ' || *f == '0' || *f == '#') { if (*f == '-') left = 1; ++f; }
        if (*f == '*') { width = va_arg(ap, int); ++f; }
        while (*f >= '0' && *f <= '9') width = width * 10 + (*f++ - '0');
        if (*f == '.') {
            ++f;
            prec = 0;
            if (*f == '*') { prec = va_arg(ap, int); ++f; }
            while (*f >= '0' && *f <= '9') prec = prec * 10 + (*f++ - '0');
        }
        while (*f == 'l' || *f == 'z' || *f == 'h') { if (*f == 'l') lng++; else if (*f == 'z') lng = 3; ++f; }
        switch (*f) {
        case 's': {
            const char *s = va_arg(ap, const char *);
            if (!s) s = "(null)";
            size_t n = strlen(s);
            if (prec >= 0 && (size_t)prec < n) n = (size_t)prec;
            put_str(&o, s, n, width, left);
            break;
        }
        case 'c': tmp[0] = (char)va_arg(ap, int); put_str(&o, tmp, 1, width, left); break;
        case 'd': case 'i': {
            long long v = lng == 2 ? va_arg(ap, long long) : lng == 1 ? va_arg(ap, long) : lng == 3 ? (long long)va_arg(ap, ptrdiff_t) : va_arg(ap, int);
            size_t n = 0;
            unsigned long long u = (unsigned long long)v;
            if (v < 0) { tmp[n++] = '-'; u = 0ULL - u; }
            n += utoa_base(tmp + n, u, 10);
            put_str(&o, tmp, n, width, left);
            break;
        }
        case 'u': case 'x': {
            unsigned long long v = lng == 2 ? va_arg(ap, unsigned long long) : lng == 1 ? va_arg(ap, unsigned long) : lng == 3 ? va_arg(ap, size_t) : va_arg(ap, unsigned);
            put_str(&o, tmp, utoa_base(tmp, v, *f == 'x' ? 16 : 10), width, left);
            break;
        }
        case 'f': case 'g': case 'e': put_str(&o, tmp, fmt_double(tmp, va_arg(ap, double), *f, prec), width, left); break;
        case '%': put(&o, '%'); break;
        default: put(&o, '%'); if (*f) put(&o, *f); else --f; break;
        }
    }
    if (cap) buf[o.len < cap ? o.len : cap - 1] = '\0';
    return (int)o.len;
}

int snprintf(char *buf, size_t cap, const char *f, ...)
{
    va_list ap;
    va_start(ap, f);
    const int n = vsnprintf(buf, cap, f, ap);
    va_end(ap);
    return n;
}
