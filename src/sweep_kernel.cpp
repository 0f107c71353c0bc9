// Highway dynamic dispatch: this file is compiled once per SIMD target.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/sweep_kernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// clang-format: the order of these includes matters.
#include <hwy/contrib/math/math-inl.h>
#include <hwy/highway.h>

#include <cmath>

#include "src/sweep_kernel.h"

HWY_BEFORE_NAMESPACE();
namespace rabrl {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// L solver lanes (1 or 8) are kChunks vectors of the tag's lanes (<= L). The update's math is
// at SweepRange in soft_value_iteration.cpp; here with fused multiply-adds (MulAdd, emulated
// where the CPU has no FMA), the same for 1 and 8 lanes.
template <int L, class D>
HWY_INLINE void SweepImpl(D d, const int* offsets, const int* first_later, const int* targets,
                          const double* g, const double* active, int lo, int hi, bool backward,
                          bool split, const double* relax, const double* own, const double* other,
                          double* dst, double* stats) {
  using V = hn::Vec<D>;
  constexpr std::size_t kN = hn::MaxLanes(d);
  constexpr int kChunks = static_cast<int>(L / kN);
  static_assert(kChunks * kN == L, "whole vectors");
  V vrise[kChunks], vfall[kChunks], vmax[kChunks];
  hn::Mask<D> vnan[kChunks];
  hn::Mask<D> act[kChunks];
  V fsc[kChunks];
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0), half = hn::Set(d, 0.5),
          slope = hn::Set(d, -0.75), cap = hn::Set(d, kSweepCap);
  for (int c = 0; c < kChunks; ++c) {
    vrise[c] = hn::LoadU(d, stats + c * kN);
    vfall[c] = hn::LoadU(d, stats + L + c * kN);
    vmax[c] = hn::LoadU(d, stats + 2 * L + c * kN);
    vnan[c] = hn::Ne(hn::LoadU(d, stats + 3 * L + c * kN), zero);
    act[c] = hn::Ne(hn::LoadU(d, active + c * kN), zero);
    fsc[c] = relax ? hn::LoadU(d, relax + c * kN) : zero;
  }
  auto update = [&](int p) HWY_ATTR {
    // sum: all neighbours; b: those not yet updated in this sweep (edges from first_later[p]
    // on when forward, before it when backward). One loop with a 0/1 weight for b: two loops
    // split at first_later[p] were 5-9% slower (their trip counts vary from cell to cell).
    V sum[kChunks], b[kChunks];
    for (int c = 0; c < kChunks; ++c) sum[c] = b[c] = zero;
    const int fl = first_later[p];
    for (int e = offsets[p]; e < offsets[p + 1]; ++e) {
      const int t = targets[e];
      const double* src = !split || (t >= lo && t < hi) ? own : other;
      const double* ge = g + static_cast<std::size_t>(e) * L;
      const double* ut = src + static_cast<std::size_t>(t) * L;
      const V w = hn::Set(d, (e >= fl) != backward ? 1.0 : 0.0);
      for (int c = 0; c < kChunks; ++c) {
        const V prod = hn::Mul(hn::LoadU(d, ge + c * kN), hn::LoadU(d, ut + c * kN));
        sum[c] = hn::Add(sum[c], prod);
        if (relax) b[c] = hn::MulAdd(prod, w, b[c]);
      }
    }
    double* up = dst + static_cast<std::size_t>(p) * L;
    for (int c = 0; c < kChunks; ++c) {
      const V old = hn::LoadU(d, up + c * kN);
      const V inv = hn::Div(one, old);
      V s = sum[c];
      if (relax) {
        // f = relax max(0, min(x (1 + x (1 + x)), 0.75 (1 - x))); s <- max(s/2, s + f (s - u)).
        const V x = hn::Mul(b[c], inv);
        const V poly = hn::Mul(x, hn::MulAdd(x, hn::Add(one, x), one));
        const V f =
            hn::Mul(fsc[c], hn::Max(zero, hn::Min(poly, hn::MulAdd(slope, x, hn::Neg(slope)))));
        s = hn::Max(hn::Mul(half, s), hn::MulAdd(f, hn::Sub(s, old), s));
      }
      vnan[c] = hn::Or(vnan[c], hn::IsNaN(s));
      s = hn::Min(cap, s);
      const V change = hn::Mul(hn::Sub(s, old), inv);
      vrise[c] = hn::Max(vrise[c], change);
      vfall[c] = hn::Min(vfall[c], change);
      vmax[c] = hn::Max(vmax[c], s);
      hn::StoreU(hn::IfThenElse(act[c], s, old), d, up + c * kN);
    }
  };
  if (backward)
    for (int p = hi - 1; p >= lo; --p) update(p);
  else
    for (int p = lo; p < hi; ++p) update(p);
  for (int c = 0; c < kChunks; ++c) {
    hn::StoreU(vrise[c], d, stats + c * kN);
    hn::StoreU(vfall[c], d, stats + L + c * kN);
    hn::StoreU(vmax[c], d, stats + 2 * L + c * kN);
    hn::StoreU(hn::IfThenElseZero(vnan[c], one), d, stats + 3 * L + c * kN);
  }
}

template <class D>
HWY_INLINE void MonotoneImpl(D d, const int* offsets, const int* targets,
                             const unsigned char* diagonal, const double* uc, double* v0, int n,
                             int lanes) {
  using V = hn::Vec<D>;
  const std::size_t kN = hn::Lanes(d);
  const int chunks = static_cast<int>(lanes / kN);
  const V inf = hn::Set(d, HUGE_VAL), sqrt2 = hn::Set(d, std::sqrt(2.0)), one = hn::Set(d, 1.0);
  for (int p = 1; p < n; ++p) {
    for (int c = 0; c < chunks; ++c) {
      V x[8];
      int k = 0;
      V best = inf;
      for (int e = offsets[p]; e < offsets[p + 1]; ++e) {
        const int t = targets[e];
        if (t >= p) continue;
        const std::size_t at = static_cast<std::size_t>(t) * lanes + c * kN;
        x[k] = hn::Add(hn::Mul(diagonal[e] ? sqrt2 : one, hn::LoadU(d, uc + at)),
                       hn::LoadU(d, v0 + at));
        best = hn::Min(best, x[k++]);
      }
      V z = hn::Zero(d);
      for (int j = 0; j < k; ++j) z = hn::Add(z, hn::Exp(d, hn::Sub(best, x[j])));
      hn::StoreU(hn::Sub(best, hn::Log(d, z)), d,
                 v0 + static_cast<std::size_t>(p) * lanes + c * kN);
    }
  }
}

template <class D>
HWY_INLINE void EdgeWeightsImpl(D d, int lanes, const int* offsets, const int* targets,
                                const unsigned char* diagonal, const double* uc, const double* v0,
                                double* g, int lo, int hi) {
  using V = hn::Vec<D>;
  const std::size_t kN = hn::Lanes(d);
  const int chunks = static_cast<int>(lanes / kN);
  const V sqrt2 = hn::Set(d, std::sqrt(2.0)), one = hn::Set(d, 1.0), floor = hn::Set(d, -700.0);
  for (int p = lo; p < hi; ++p)
    for (int e = offsets[p]; e < offsets[p + 1]; ++e) {
      const std::size_t at_p = static_cast<std::size_t>(p) * lanes,
                        at_t = static_cast<std::size_t>(targets[e]) * lanes;
      const V len = diagonal[e] ? sqrt2 : one;
      for (int c = 0; c < chunks; ++c) {
        const V x = hn::Sub(hn::Sub(hn::LoadU(d, v0 + at_p + c * kN),
                                    hn::Mul(len, hn::LoadU(d, uc + at_t + c * kN))),
                            hn::LoadU(d, v0 + at_t + c * kN));
        hn::StoreU(hn::Exp(d, hn::Max(x, floor)), d,
                   g + static_cast<std::size_t>(e) * lanes + c * kN);
      }
    }
}

void EdgeWeightsPassImpl(int lanes, const int* offsets, const int* targets,
                         const unsigned char* diagonal, const double* uc, const double* v0,
                         double* g, int lo, int hi) {
  if (lanes == 1) {
    const hn::CappedTag<double, 1> d1;
    EdgeWeightsImpl(d1, 1, offsets, targets, diagonal, uc, v0, g, lo, hi);
  } else {
    const hn::CappedTag<double, 8> d8;
    EdgeWeightsImpl(d8, lanes, offsets, targets, diagonal, uc, v0, g, lo, hi);
  }
}

void MonotonePassImpl(int lanes, const int* offsets, const int* targets,
                      const unsigned char* diagonal, const double* uc, double* v0, int n) {
  if (lanes == 1) {
    const hn::CappedTag<double, 1> d1;
    MonotoneImpl(d1, offsets, targets, diagonal, uc, v0, n, 1);
  } else {
    const hn::CappedTag<double, 8> d8;
    MonotoneImpl(d8, offsets, targets, diagonal, uc, v0, n, lanes);
  }
}

void SweepLanesImpl(int lanes, const int* offsets, const int* first_later, const int* targets,
                    const double* g, const double* active, int lo, int hi, bool backward,
                    bool split, const double* relax, const double* own, const double* other,
                    double* dst, double* stats) {
  if (lanes == 1) {
    const hn::CappedTag<double, 1> d1;
    SweepImpl<1>(d1, offsets, first_later, targets, g, active, lo, hi, backward, split, relax, own,
                 other, dst, stats);
  } else {
    // At most 8 doubles per vector, so that the 8 lanes are a whole number of vectors.
    const hn::CappedTag<double, 8> d8;
    SweepImpl<8>(d8, offsets, first_later, targets, g, active, lo, hi, backward, split, relax, own,
                 other, dst, stats);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace rabrl
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace rabrl {
HWY_EXPORT(SweepLanesImpl);
HWY_EXPORT(MonotonePassImpl);
HWY_EXPORT(EdgeWeightsPassImpl);

void MonotonePass(int lanes, const int* offsets, const int* targets, const unsigned char* diagonal,
                  const double* uc, double* v0, int n) {
  HWY_DYNAMIC_DISPATCH(MonotonePassImpl)(lanes, offsets, targets, diagonal, uc, v0, n);
}

void EdgeWeightsPass(int lanes, const int* offsets, const int* targets,
                     const unsigned char* diagonal, const double* uc, const double* v0, double* g,
                     int lo, int hi) {
  HWY_DYNAMIC_DISPATCH(EdgeWeightsPassImpl)(lanes, offsets, targets, diagonal, uc, v0, g, lo, hi);
}

void SweepLanes(int lanes, const int* offsets, const int* first_later, const int* targets,
                const double* g, const double* active, int lo, int hi, bool backward, bool split,
                const double* relax, const double* own, const double* other, double* dst,
                double* stats) {
  HWY_DYNAMIC_DISPATCH(SweepLanesImpl)
  (lanes, offsets, first_later, targets, g, active, lo, hi, backward, split, relax, own, other, dst,
   stats);
}
}  // namespace rabrl
#endif
