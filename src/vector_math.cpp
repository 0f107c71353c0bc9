// Highway dynamic dispatch: this file is compiled once per SIMD target.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/vector_math.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// clang-format: the order of these includes matters.
#include <hwy/contrib/math/math-inl.h>
#include <hwy/highway.h>

#include <algorithm>
#include <cmath>

HWY_BEFORE_NAMESPACE();
namespace rabrl {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void ExpArrayImpl(const double* in, double* out, std::size_t n) {
  const hn::ScalableTag<double> d;
  const std::size_t lanes = hn::Lanes(d);
  const auto lo = hn::Set(d, -700.0);
  std::size_t i = 0;
  for (; i + lanes <= n; i += lanes)
    hn::StoreU(hn::Exp(d, hn::Max(hn::LoadU(d, in + i), lo)), d, out + i);
  if (i < n) {
    HWY_ALIGN double buf[HWY_MAX_BYTES / sizeof(double)];
    for (std::size_t k = 0; k < lanes; ++k) buf[k] = i + k < n ? in[i + k] : 0.0;
    hn::Store(hn::Exp(d, hn::Max(hn::Load(d, buf), lo)), d, buf);
    for (std::size_t k = 0; i + k < n; ++k) out[i + k] = buf[k];
  }
}

void LogSumExpRowsImpl(const double* x, std::size_t rows, std::size_t cols, double* out) {
  // Lanes run over rows (independent soft-mins), columns are the 8 moves.
  const hn::ScalableTag<double> d;
  const std::size_t lanes = hn::Lanes(d);
  HWY_ALIGN double tmp[HWY_MAX_BYTES / sizeof(double)];
  std::size_t r = 0;
  for (; r + lanes <= rows; r += lanes) {
    auto m = hn::Set(d, -1e300);
    for (std::size_t c = 0; c < cols; ++c) {
      for (std::size_t k = 0; k < lanes; ++k) tmp[k] = x[(r + k) * cols + c];
      m = hn::Max(m, hn::Load(d, tmp));
    }
    auto s = hn::Zero(d);
    for (std::size_t c = 0; c < cols; ++c) {
      for (std::size_t k = 0; k < lanes; ++k) tmp[k] = x[(r + k) * cols + c];
      s = hn::Add(s, hn::Exp(d, hn::Sub(hn::Load(d, tmp), m)));
    }
    hn::StoreU(hn::Add(m, hn::Log(d, s)), d, out + r);
  }
  for (; r < rows; ++r) {
    double m = -1e300;
    for (std::size_t c = 0; c < cols; ++c) m = std::max(m, x[r * cols + c]);
    double s = 0.0;
    for (std::size_t c = 0; c < cols; ++c) s += std::exp(x[r * cols + c] - m);
    out[r] = m + std::log(s);
  }
}

const char* TargetNameImpl() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace rabrl
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include "rabrl/vector_math.h"

namespace rabrl {
HWY_EXPORT(ExpArrayImpl);
HWY_EXPORT(LogSumExpRowsImpl);
HWY_EXPORT(TargetNameImpl);

void ExpArray(const double* in, double* out, std::size_t n) {
  HWY_DYNAMIC_DISPATCH(ExpArrayImpl)(in, out, n);
}
void LogSumExpRows(const double* x, std::size_t rows, std::size_t cols, double* out) {
  HWY_DYNAMIC_DISPATCH(LogSumExpRowsImpl)(x, rows, cols, out);
}
const char* SimdTargetName() { return HWY_DYNAMIC_DISPATCH(TargetNameImpl)(); }
}  // namespace rabrl
#endif
