#pragma once
// Vectorized transcendental kernels (Google Highway, runtime dispatch to the best SIMD target of
// the CPU it runs on: SSE4, AVX2, AVX-512, ...). No -march flags are needed.
#include <cstddef>

namespace rabrl {

// out[i] = exp(in[i]). Inputs below -700 give values below 1e-304 (treated as 0 by callers).
void ExpArray(const double* in, double* out, std::size_t n);
// log(sum_i exp(x[i])) for each row of `rows` x `cols` values, stable (max shift): the soft-min
// kernel of log-space value iteration, measured alone in bench/bench_kernels.
void LogSumExpRows(const double* x, std::size_t rows, std::size_t cols, double* out);
// Name of the SIMD target chosen at run time.
const char* SimdTargetName();

}  // namespace rabrl
