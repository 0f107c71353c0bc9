#pragma once
// The inner loop of the lane-batched soft value iteration (soft_value_iteration.cpp), for
// kSweepLanes = 8 interleaved lanes, vectorized with Highway and dispatched at run time (SSE2 to
// AVX-512). Internal to the core library.
#include <cstddef>

namespace rabrl {

constexpr int kSweepLanes = 8;

// One Gauss-Seidel sweep over positions [lo, hi): u(p) = sum_e g(p, e) u(t_e) for 8 lanes, with
// u(t) read from `own` when lo <= t < hi or `split` is false, else from `other`, and written to
// dst; lanes whose `active` is 0 keep their value. res and umax (8 each) accumulate the largest
// |s - u| / min(s, u) and the largest s. Every lane's operations are the scalar ones, in the
// same order (separate multiply and add), so the bits equal a one-lane sweep's.
void SweepLanes8(const int* offsets, const int* targets, const double* g, const double* active,
                 int lo, int hi, bool backward, bool split, const double* own, const double* other,
                 double* dst, double* res, double* umax);

// The reference V0 of L interleaved lanes (L = 1 or 8): position 0 has V0 = 0, and for
// p = 1 .. n-1, over the edges e of p toward earlier positions t < p (at least one exists),
//   x_e = len_e uc(t) + V0(t),  V0(p) = m - log sum_e exp(m - x_e),  m = min_e x_e,
// len_e = sqrt 2 for a diagonal, else 1. Vectorized over lanes with Highway's exp and log, so a
// lane's bits do not depend on L.
void MonotonePass(int lanes, const int* offsets, const int* targets,
                  const unsigned char* diagonal, const double* uc, double* v0, int n);

}  // namespace rabrl
