#include "rcs/vec_math.hpp"

#include <cmath>

#if defined(__x86_64__) && defined(__GLIBC__)
#include <emmintrin.h>
#define RCS_LIBMVEC 1
// glibc's vector ABI names (x86-64, SSE, two lanes, one vector argument).
extern "C" __m128d _ZGVbN2v_sin(__m128d);
extern "C" __m128d _ZGVbN2v_cos(__m128d);
extern "C" __m128d _ZGVbN2v_tanh(__m128d);
#endif

namespace rcs {

#ifdef RCS_LIBMVEC
namespace {

// f over x[0..n) in pairs; an odd last value goes in both lanes, so every
// value passes through the same vector code.
template <class F>
void pairs(F f, const double* x, int n, double* y) {
  int i = 0;
  for (; i + 1 < n; i += 2) _mm_storeu_pd(y + i, f(_mm_loadu_pd(x + i)));
  if (i < n) y[i] = _mm_cvtsd_f64(f(_mm_set1_pd(x[i])));
}

}  // namespace

void sin_cos(const double* x, int n, double* s, double* c) {
  pairs(_ZGVbN2v_sin, x, n, s);
  pairs(_ZGVbN2v_cos, x, n, c);
}

void tanh_n(const double* x, int n, double* t) { pairs(_ZGVbN2v_tanh, x, n, t); }

#else

void sin_cos(const double* x, int n, double* s, double* c) {
  for (int i = 0; i < n; ++i) {
    s[i] = std::sin(x[i]);
    c[i] = std::cos(x[i]);
  }
}

void tanh_n(const double* x, int n, double* t) {
  for (int i = 0; i < n; ++i) t[i] = std::tanh(x[i]);
}

#endif

}  // namespace rcs
