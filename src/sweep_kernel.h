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

// One Gauss-Seidel sweep over positions [lo, hi) for L = `lanes` interleaved lanes (1 or 8;
// soft_value_iteration.cpp has the update's math): s = sum of g(p, e) u(t_e) over all moves
// of p, b the same over the moves to cells not yet updated in this sweep (t > p forward, t < p
// backward; edges [offsets[p], first_later[p]) go to t < p), u(t) read from `own` when
// lo <= t < hi or `split` is false, else from `other`; the new u(p) (written to dst) is s, or
// with `relax` (L per-lane scales of f, or null) the adaptively over-relaxed value. Lanes whose
// `active` is 0 keep their value. stats (4 x L) accumulate per lane the largest (s - u) / u,
// the smallest (s - u) / u, the largest s, and 1 if some s was NaN. One kernel for 1 and 8
// lanes, so a lane's bits do not depend on L.
void SweepLanes(int lanes, const int* offsets, const int* first_later, const int* targets,
                const double* g, const double* active, int lo, int hi, bool backward, bool split,
                const double* relax, const double* own, const double* other, double* dst,
                double* stats);

// The reference V0 of L interleaved lanes (L = 1 or 8): position 0 has V0 = 0, and for
// p = 1 .. n-1, over the edges e of p toward earlier positions t < p (at least one exists),
//   x_e = len_e uc(t) + V0(t),  V0(p) = m - log sum_e exp(m - x_e),  m = min_e x_e,
// len_e = sqrt 2 for a diagonal, else 1. Vectorized over lanes with Highway's exp and log, so a
// lane's bits do not depend on L.
void MonotonePass(int lanes, const int* offsets, const int* targets, const unsigned char* diagonal,
                  const double* uc, double* v0, int n);

// Edge weights g(p, e) = exp(max(V0(p) - len_e uc(t) - V0(t), -700)) of L interleaved lanes
// (L = 1 or 8) for positions [lo, hi), t the edge's target: the exponent's operations are the
// scalar ones in order, and Highway's exp is the one of ExpArray, so the bits equal an
// exponent computed in scalar code and passed through ExpArray.
void EdgeWeightsPass(int lanes, const int* offsets, const int* targets,
                     const unsigned char* diagonal, const double* uc, const double* v0, double* g,
                     int lo, int hi);

}  // namespace rabrl
