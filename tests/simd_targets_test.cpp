// Run-time SIMD dispatch without libhwy.so (src/simd_targets.cpp): the target it picks is the
// best compiled one whose extensions libgcc's own CPU detection reports.
#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <string>

#include "rabrl/vector_math.h"

namespace rabrl {
namespace {

TEST(SimdTargets, DispatchPicksTheBestCompiledTargetTheCpuSupports) {
  __builtin_cpu_init();
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                    __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
  const bool avx3 = avx2 && __builtin_cpu_supports("avx512f") &&
                    __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
                    __builtin_cpu_supports("avx512bw");
  const bool sse4 = __builtin_cpu_supports("sse4.2") && __builtin_cpu_supports("pclmul") &&
                    __builtin_cpu_supports("aes");
  const bool ssse3 = __builtin_cpu_supports("ssse3");
  // The targets the library compiles (HWY_TARGETS), best first.
  std::int64_t expected = HWY_SCALAR;
  for (std::int64_t t : {HWY_AVX3, HWY_AVX2, HWY_SSE4, HWY_SSSE3, HWY_EMU128}) {
    const bool cpu = t == HWY_AVX3    ? avx3
                     : t == HWY_AVX2  ? avx2
                     : t == HWY_SSE4  ? sse4
                     : t == HWY_SSSE3 ? ssse3
                                      : true;
    if ((HWY_TARGETS & t) != 0 && cpu) {
      expected = t;
      break;
    }
  }
  EXPECT_EQ(std::string(SimdTargetName()), hwy::TargetName(expected));
  EXPECT_NE(hwy::SupportedTargets() & expected, 0);
}

}  // namespace
}  // namespace rabrl
