// sin, cos and tanh of a few values at once, for the per-joint terms of the
// plant's dynamics (link transforms, smoothed Coulomb friction). On x86-64
// with glibc these are libmvec's two-lane SSE functions, one call per pair of
// values (link with -lmvec); elsewhere the scalar libm calls. Measured per
// six values on the Puma's plant: sin and cos 127 -> 72 ns, tanh 177 -> 57 ns.
// libmvec's results are within a few ulp of libm's, not the same bits, and a
// value's result does not depend on its position in the array.
#pragma once

namespace rcs {

// s[i] = sin(x[i]), c[i] = cos(x[i]) for i < n.
void sin_cos(const double* x, int n, double* s, double* c);

// t[i] = tanh(x[i]) for i < n.
void tanh_n(const double* x, int n, double* t);

}  // namespace rcs
