#pragma once
// The inner loop of the lane-batched soft value iteration (soft_value_iteration.cpp), for
// kSweepLanes = 8 interleaved lanes, vectorized with Highway and dispatched at run time (SSE2 to
// AVX-512). Internal to the core library.
#include <cstddef>

namespace rabrl {

constexpr int kSweepLanes = 8;
// A sweep caps u here (far below overflow), and the solver re-bases the lane after the sweep:
// an over-relaxed sweep can raise u by e^700 along a long maze corridor in one go.
constexpr double kSweepCap = 1e300;

// One Gauss-Seidel sweep over positions [lo, hi) for 8 lanes (soft_value_iteration.cpp has
// the update's math): a = sum of g(p, e) u(t_e) over the neighbours already updated in this
// sweep (t < p forward, t > p backward; edges [offsets[p], first_later[p]) go to t < p), b over
// the others, u(t) read from `own` when lo <= t < hi or `split` is false, else from `other`;
// the new u(p) (written to dst) is a + b, or with `relax` (8 per-lane scales of f, or null) the
// adaptively over-relaxed value.
// Lanes whose `active` is 0 keep their value. stats (4 x 8) accumulate per lane the largest
// (s - u) / u, the largest (u - s) / u, the largest s, and 1 if some s was NaN. Every lane's operations are the
// scalar ones, in the same order (separate multiply and add), so the bits equal a one-lane
// sweep's.
void SweepLanes8(const int* offsets, const int* first_later, const int* targets, const double* g,
                 const double* active, int lo, int hi, bool backward, bool split,
                 const double* relax, const double* own, const double* other, double* dst,
                 double* stats);

// The reference V0 of L interleaved lanes (L = 1 or 8): position 0 has V0 = 0, and for
// p = 1 .. n-1, over the edges e of p toward earlier positions t < p (at least one exists),
//   x_e = len_e uc(t) + V0(t),  V0(p) = m - log sum_e exp(m - x_e),  m = min_e x_e,
// len_e = sqrt 2 for a diagonal, else 1. Vectorized over lanes with Highway's exp and log, so a
// lane's bits do not depend on L.
void MonotonePass(int lanes, const int* offsets, const int* targets, const unsigned char* diagonal,
                  const double* uc, double* v0, int n);

}  // namespace rabrl
