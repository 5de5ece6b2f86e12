#include "fw_limits.h"

#include <string.h>

void fw_window_init(fw_window *w, int size)
{
    memset(w, 0, sizeof(*w));
    w->size = size < 0 ? 0 : size > FW_WINDOW_MAX ? FW_WINDOW_MAX : size;
}

static int bit_get(const fw_window *w, int i)
{
    return (int)((w->bits[i >> 5] >> (i & 31)) & 1u);
}

static void bit_put(fw_window *w, int i, int v)
{
    const uint32_t m = 1u << (i & 31);
    if (v) w->bits[i >> 5] |= m;
    else w->bits[i >> 5] &= ~m;
}

void fw_window_push(fw_window *w, int one)
{
    if (w->size == 0) return;
    if (w->len == w->size) w->ones -= bit_get(w, w->pos);
    else w->len++;
    bit_put(w, w->pos, one ? 1 : 0);
    w->ones += one ? 1 : 0;
    w->pos = (w->pos + 1) % w->size;
}

void fw_window_mark_last(fw_window *w)
{
    if (w->len == 0) return;
    const int last = (w->pos + w->size - 1) % w->size;
    if (bit_get(w, last)) return;
    bit_put(w, last, 1);
    w->ones++;
}

int fw_window_full(const fw_window *w)
{
    return w->size > 0 && w->len == w->size;
}

double fw_window_share(const fw_window *w)
{
    return w->len ? (double)w->ones / (double)w->len : 1.0;
}

double fw_rate_limit(double want, double prev, double max_step, int *clamped)
{
    if (!(max_step > 0.0)) return want;
    if (want > prev + max_step) { *clamped = 1; return prev + max_step; }
    if (want < prev - max_step) { *clamped = 1; return prev - max_step; }
    return want;
}

double fw_safe_ramp(int j, int R, double tau_last, double D, double qd, double tau_max)
{
    if (j < 0 || j >= R) return 0.0;
    const double s = 1.0 - (double)(j + 1) / (double)R;
    double t = s * tau_last - D * qd;
    if (t > tau_max) t = tau_max;
    if (t < -tau_max) t = -tau_max;
    return t;
}
