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

// Lanes of the vector type <= 8 always (a 16-byte vector holds 2 doubles, AVX-512 8): the 8
// solver lanes are kChunks vectors.
template <class D>
HWY_INLINE void SweepImpl(D d, const int* offsets, const int* targets, const double* g,
                          const double* active, int lo, int hi, bool backward, bool split,
                          const double* own, const double* other, double* dst, double* res,
                          double* umax) {
  using V = hn::Vec<D>;
  constexpr std::size_t kN = hn::MaxLanes(d);
  constexpr int kChunks = static_cast<int>(8 / kN);
  V vres[kChunks], vmax[kChunks];
  hn::Mask<D> act[kChunks];
  const V zero = hn::Zero(d);
  for (int c = 0; c < kChunks; ++c) {
    vres[c] = hn::LoadU(d, res + c * kN);
    vmax[c] = hn::LoadU(d, umax + c * kN);
    act[c] = hn::Ne(hn::LoadU(d, active + c * kN), zero);
  }
  auto update = [&](int p) HWY_ATTR {
    V acc[kChunks];
    for (int c = 0; c < kChunks; ++c) acc[c] = zero;
    for (int e = offsets[p]; e < offsets[p + 1]; ++e) {
      const int t = targets[e];
      const double* src = !split || (t >= lo && t < hi) ? own : other;
      const double* ge = g + static_cast<std::size_t>(e) * 8;
      const double* ut = src + static_cast<std::size_t>(t) * 8;
      for (int c = 0; c < kChunks; ++c)
        acc[c] = hn::Add(acc[c], hn::Mul(hn::LoadU(d, ge + c * kN), hn::LoadU(d, ut + c * kN)));
    }
    double* up = dst + static_cast<std::size_t>(p) * 8;
    for (int c = 0; c < kChunks; ++c) {
      const V old = hn::LoadU(d, up + c * kN);
      const V change = hn::Div(hn::Abs(hn::Sub(acc[c], old)), hn::Min(acc[c], old));
      vres[c] = hn::Max(vres[c], change);
      vmax[c] = hn::Max(vmax[c], acc[c]);
      hn::StoreU(hn::IfThenElse(act[c], acc[c], old), d, up + c * kN);
    }
  };
  if (backward)
    for (int p = hi - 1; p >= lo; --p) update(p);
  else
    for (int p = lo; p < hi; ++p) update(p);
  for (int c = 0; c < kChunks; ++c) {
    hn::StoreU(vres[c], d, res + c * kN);
    hn::StoreU(vmax[c], d, umax + c * kN);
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

void SweepLanes8Impl(const int* offsets, const int* targets, const double* g, const double* active,
                     int lo, int hi, bool backward, bool split, const double* own,
                     const double* other, double* dst, double* res, double* umax) {
  // At most 8 doubles per vector, so that the 8 lanes are a whole number of vectors.
  const hn::CappedTag<double, 8> d;
  SweepImpl(d, offsets, targets, g, active, lo, hi, backward, split, own, other, dst, res, umax);
}

}  // namespace HWY_NAMESPACE
}  // namespace rabrl
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace rabrl {
HWY_EXPORT(SweepLanes8Impl);
HWY_EXPORT(MonotonePassImpl);

void MonotonePass(int lanes, const int* offsets, const int* targets,
                  const unsigned char* diagonal, const double* uc, double* v0, int n) {
  HWY_DYNAMIC_DISPATCH(MonotonePassImpl)(lanes, offsets, targets, diagonal, uc, v0, n);
}

void SweepLanes8(const int* offsets, const int* targets, const double* g, const double* active,
                 int lo, int hi, bool backward, bool split, const double* own, const double* other,
                 double* dst, double* res, double* umax) {
  HWY_DYNAMIC_DISPATCH(SweepLanes8Impl)
  (offsets, targets, g, active, lo, hi, backward, split, own, other, dst, res, umax);
}
}  // namespace rabrl
#endif
