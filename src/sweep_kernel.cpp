// Highway dynamic dispatch: this file is compiled once per SIMD target.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/sweep_kernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// clang-format: the order of these includes matters.
#include <hwy/cache_control.h>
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
// where the CPU has no FMA), the same for 1 and 8 lanes. The move weight
// g = a 2^clamp(K + J(p) - J(t)) is built from its parts in integer arithmetic on the exponent
// bits: a in [1, 2) and the clamp to [-kMoveExpLimit, kMoveExpLimit] keep it a normal double, so
// this is exact and equals std::ldexp(a, E).
constexpr int kPrefetch = 24;  // positions ahead: 8-64 measured, 24 best

template <int L, bool kStored, class D>
HWY_INLINE void SweepImpl(D d, const SweepArgs& a, double* stats) {
  using V = hn::Vec<D>;
  const hn::Rebind<std::int32_t, D> di;
  const hn::Rebind<std::int64_t, D> dl;
  using VI = hn::Vec<decltype(di)>;
  constexpr std::size_t kN = hn::MaxLanes(d);
  constexpr int kChunks = static_cast<int>(L / kN);
  static_assert(kChunks * kN == L, "whole vectors");
  V vrise[kChunks], vfall[kChunks], vmax[kChunks];
  hn::Mask<D> vnan[kChunks];
  hn::Mask<D> act[kChunks];
  V fsc[kChunks];
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0), half = hn::Set(d, 0.5),
          slope = hn::Set(d, -0.75), cap = hn::Set(d, kSweepCap);
  const VI emin = hn::Set(di, -kMoveExpLimit), emax = hn::Set(di, kMoveExpLimit);
  for (int c = 0; c < kChunks; ++c) {
    vrise[c] = hn::LoadU(d, stats + c * kN);
    vfall[c] = hn::LoadU(d, stats + L + c * kN);
    vmax[c] = hn::LoadU(d, stats + 2 * L + c * kN);
    vnan[c] = hn::Ne(hn::LoadU(d, stats + 3 * L + c * kN), zero);
    act[c] = hn::Ne(hn::LoadU(d, a.active + c * kN), zero);
    fsc[c] = a.relax ? hn::LoadU(d, a.relax + c * kN) : zero;
  }
  const bool relax = a.relax != nullptr;
  auto update = [&](int p) HWY_ATTR {
    // sum: all neighbours; b: those not yet updated in this sweep (edges from first_later[p]
    // on when forward, before it when backward). One loop with a 0/1 weight for b: two loops
    // split at first_later[p] were 5-9% slower (their trip counts vary from cell to cell).
    V sum[kChunks], b[kChunks];
    VI jp[kChunks];
    for (int c = 0; c < kChunks; ++c) {
      sum[c] = b[c] = zero;
      jp[c] = hn::LoadU(di, a.ref_exp + static_cast<std::size_t>(p) * L + c * kN);
    }
    const int fl = a.first_later[p];
    // The farthest not-yet-updated neighbour of the cell kPrefetch positions on is read for
    // the first time in this sweep: ask for its lines early (the hardware prefetcher does not
    // follow the order's jumps; measured ~10% on the 512^2 learn workload).
    const int q = a.backward ? p - kPrefetch : p + kPrefetch;
    if (q >= a.lo && q < a.hi) {
      const int t = a.backward ? a.targets[a.offsets[q]] : a.targets[a.offsets[q + 1] - 1];
      hwy::Prefetch(a.own + static_cast<std::size_t>(t) * L);
      if (!kStored) hwy::Prefetch(a.ref_exp + static_cast<std::size_t>(t) * L);
    }
    for (int e = a.offsets[p]; e < a.offsets[p + 1]; ++e) {
      const int t = a.targets[e];
      const double* src = !a.split || (t >= a.lo && t < a.hi) ? a.own : a.other;
      const std::size_t kt = static_cast<std::size_t>(a.kinds[e]) * L,
                        tt = static_cast<std::size_t>(t) * L;
      const V w = hn::Set(d, static_cast<double>((e >= fl) ^ a.backward));
      for (int c = 0; c < kChunks; ++c) {
        V g;
        if (kStored) {
          g = hn::LoadU(d, a.g + static_cast<std::size_t>(e) * L + c * kN);
        } else {
          const VI ex = hn::Min(
              emax, hn::Max(emin, hn::Sub(hn::Add(hn::LoadU(di, a.factor_exp + kt + c * kN), jp[c]),
                                          hn::LoadU(di, a.ref_exp + tt + c * kN))));
          g = hn::BitCast(d, hn::Add(hn::BitCast(dl, hn::LoadU(d, a.factor_mant + kt + c * kN)),
                                     hn::ShiftLeft<52>(hn::PromoteTo(dl, ex))));
        }
        const V prod = hn::Mul(g, hn::LoadU(d, src + tt + c * kN));
        sum[c] = hn::Add(sum[c], prod);
        if (relax) b[c] = hn::MulAdd(prod, w, b[c]);
      }
    }
    double* up = a.dst + static_cast<std::size_t>(p) * L;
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
  if (a.backward)
    for (int p = a.hi - 1; p >= a.lo; --p) update(p);
  else
    for (int p = a.lo; p < a.hi; ++p) update(p);
  for (int c = 0; c < kChunks; ++c) {
    hn::StoreU(vrise[c], d, stats + c * kN);
    hn::StoreU(vfall[c], d, stats + L + c * kN);
    hn::StoreU(vmax[c], d, stats + 2 * L + c * kN);
    hn::StoreU(hn::IfThenElseZero(vnan[c], one), d, stats + 3 * L + c * kN);
  }
}

template <class D>
HWY_INLINE double MonotoneImpl(D d, const MonotoneArgs& a, int lanes) {
  using V = hn::Vec<D>;
  const std::size_t kN = hn::Lanes(d);
  const int chunks = static_cast<int>(lanes / kN);
  const V inf = hn::Set(d, HUGE_VAL);
  V vmax = hn::Zero(d);
  for (int p = 1; p < a.n; ++p) {
    for (int c = 0; c < chunks; ++c) {
      V x[8];
      int k = 0;
      V best = inf;
      for (int e = a.offsets[p]; e < a.first_later[p]; ++e) {
        const std::size_t at = static_cast<std::size_t>(a.targets[e]) * lanes + c * kN,
                          kt = static_cast<std::size_t>(a.kinds[e]) * lanes + c * kN;
        x[k] = hn::Add(hn::LoadU(d, a.move_cost + kt), hn::LoadU(d, a.v0 + at));
        best = hn::Min(best, x[k++]);
      }
      V z = hn::Zero(d);
      for (int j = 0; j < k; ++j) z = hn::Add(z, hn::Exp(d, hn::Sub(best, x[j])));
      const V v = hn::Sub(best, hn::Log(d, z));
      const std::size_t at = static_cast<std::size_t>(p) * lanes + c * kN;
      hn::StoreU(v, d, a.v0 + at);
      vmax = hn::Max(vmax, hn::Abs(v));
    }
  }
  return hn::GetLane(hn::MaxOfLanes(d, vmax));
}

// J = ceil(V0 / ln 2) and u = exp(J ln 2 - V0) for positions 1 .. n-1 (v0 may be u itself:
// each position is read before it is written).
template <class D>
HWY_INLINE void ReferenceImpl(D d, const MonotoneArgs& a, int lanes) {
  using V = hn::Vec<D>;
  const hn::Rebind<std::int32_t, D> di;
  const std::size_t kN = hn::Lanes(d);
  const V ln2 = hn::Set(d, std::log(2.0));
  for (std::size_t at = static_cast<std::size_t>(lanes); at < static_cast<std::size_t>(a.n) * lanes;
       at += kN) {
    const V v = hn::LoadU(d, a.v0 + at);
    const V j = hn::Ceil(hn::Div(v, ln2));
    hn::StoreU(hn::DemoteTo(di, j), di, a.ref_exp + at);
    hn::StoreU(hn::Exp(d, hn::Sub(hn::Mul(j, ln2), v)), d, a.u + at);
  }
}

double MonotonePassImpl(int lanes, const MonotoneArgs& a) {
  if (lanes == 1) {
    const hn::CappedTag<double, 1> d1;
    return MonotoneImpl(d1, a, 1);
  }
  const hn::CappedTag<double, 8> d8;
  return MonotoneImpl(d8, a, lanes);
}

void MonotoneReferenceImpl(int lanes, const MonotoneArgs& a) {
  if (lanes == 1) {
    const hn::CappedTag<double, 1> d1;
    ReferenceImpl(d1, a, 1);
    return;
  }
  const hn::CappedTag<double, 8> d8;
  ReferenceImpl(d8, a, lanes);
}

void SweepLanesImpl(int lanes, const SweepArgs& a, double* stats) {
  if (lanes == 1) {
    const hn::CappedTag<double, 1> d1;
    if (a.g)
      SweepImpl<1, true>(d1, a, stats);
    else
      SweepImpl<1, false>(d1, a, stats);
  } else {
    // At most 8 doubles per vector, so that the 8 lanes are a whole number of vectors.
    const hn::CappedTag<double, 8> d8;
    SweepImpl<8, false>(d8, a, stats);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace rabrl
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace rabrl {
HWY_EXPORT(SweepLanesImpl);
HWY_EXPORT(MonotonePassImpl);
HWY_EXPORT(MonotoneReferenceImpl);

double MonotonePass(int lanes, const MonotoneArgs& args) {
  return HWY_DYNAMIC_DISPATCH(MonotonePassImpl)(lanes, args);
}

void MonotoneReference(int lanes, const MonotoneArgs& args) {
  HWY_DYNAMIC_DISPATCH(MonotoneReferenceImpl)(lanes, args);
}

void SweepLanes(int lanes, const SweepArgs& a, double* stats) {
  HWY_DYNAMIC_DISPATCH(SweepLanesImpl)(lanes, a, stats);
}
}  // namespace rabrl
#endif
