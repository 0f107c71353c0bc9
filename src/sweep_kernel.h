#pragma once
// The inner loop of the lane-batched soft value iteration (soft_value_iteration.cpp), for
// kSweepLanes = 8 interleaved lanes, vectorized with Highway and dispatched at run time (SSE2 to
// AVX-512). Internal to the core library.
#include <cstddef>
#include <cstdint>

namespace rabrl {

constexpr int kSweepLanes = 8;
// A sweep caps u here (far below overflow), and the solver re-bases the lane after the sweep:
// an over-relaxed sweep can raise u by e^700 along a long maze corridor in one go.
constexpr double kSweepCap = 1e300;
// The binary exponent of a move weight is clamped to +-1000: 2^-1000 ~ e^-693 is the floor of
// a move's weight (a move that much worse than the cell's best adds nothing a double can hold)
// and 2^1000 a transient cap; with a mantissa in [1, 2) the weight is always a normal double.
constexpr std::int32_t kMoveExpLimit = 1000;

// One Gauss-Seidel sweep over positions [lo, hi) of L interleaved lanes (L = 1 or 8).
// The move weight of edge e from p to t (soft_value_iteration.cpp has the math) is
//   g(p, e) = m(k) 2^clamp(E(k) + J(p) - J(t)),   k = kinds[e] (2 x target's row + diagonal),
// m, E the mantissa in [1, 2) and binary exponent of exp(-len uc) per kind and lane, J the
// reference's binary exponent per position and lane (V0 = J ln 2); with 8 lanes it is built on
// the fly, so the sweep streams no per-edge, per-lane array (one lane reads it stored: `g`). s =
// sum of g(p, e) u(t) over all moves of p, b the same over the moves to cells not yet updated in
// this sweep (t > p forward, t < p backward; edges [offsets[p], first_later[p]) go to t < p), u(t)
// read from `own` when lo <= t < hi or `split` is false, else from `other`; the new u(p) (written
// to dst) is s, or with `relax` (L per-lane scales of f, or null) the adaptively over-relaxed
// value. Lanes whose `active` is 0 keep their value.
struct SweepArgs {
  const int* offsets = nullptr;
  const int* first_later = nullptr;
  const int* targets = nullptr;
  const int* kinds = nullptr;
  const double* factor_mant = nullptr;       // kind x lane
  const std::int32_t* factor_exp = nullptr;  // kind x lane
  const std::int32_t* ref_exp = nullptr;     // position x lane: J
  // L = 1 only, or null: g per edge, stored (the same bits as built on the fly). One lane has
  // no memory traffic to save, and the on-the-fly build costs it ~20% (BM_Solve/512).
  const double* g = nullptr;
  const double* active = nullptr;  // L
  const double* relax = nullptr;   // L, or null: plain Gauss-Seidel
  const double* own = nullptr;
  const double* other = nullptr;
  double* dst = nullptr;
  int lo = 0, hi = 0;
  bool backward = false, split = false;
};
// stats (4 x L) accumulate per lane the largest (s - u) / u, the smallest (s - u) / u, the
// largest s, and 1 if some s was NaN. One kernel for 1 and 8 lanes, so a lane's bits do not
// depend on L.
void SweepLanes(int lanes, const SweepArgs& args, double* stats);

// The reference V0 of L interleaved lanes (L = 1 or 8), with the solver's start from it: position
// 0 has V0 = 0 (its J and u are not written), and for p = 1 .. n-1, over the edges e of p toward
// earlier positions, [offsets[p], first_later[p]) (at least one exists),
//   x_e = c(k_e) + V0(t),  V0(p) = m - log sum_e exp(m - x_e),  m = min_e x_e,
// c(k) = len uc of move kind k (GoalOrder::move_kind) per lane, into v0. Vectorized over lanes
// with Highway's exp and log, so a lane's bits do not depend on L. Returns max |V0|.
// MonotoneReference then sets J(p) = ceil(V0(p) / ln 2) and u(p) = exp(J(p) ln 2 - V0(p)) in
// [1, 2) for p >= 1; v0 may be the u array itself (V0 is needed only until then, so the solver
// keeps no V0 array of its own: 8 bytes per position and lane).
struct MonotoneArgs {
  const int* offsets = nullptr;
  const int* first_later = nullptr;
  const int* targets = nullptr;
  const int* kinds = nullptr;
  const double* move_cost = nullptr;  // kind x lane
  double* v0 = nullptr;               // position x lane; position 0 must hold 0 (may be u)
  std::int32_t* ref_exp = nullptr;    // position x lane: J
  double* u = nullptr;                // position x lane
  int n = 0;
};
double MonotonePass(int lanes, const MonotoneArgs& args);
void MonotoneReference(int lanes, const MonotoneArgs& args);

}  // namespace rabrl
