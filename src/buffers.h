#pragma once
// Large per-map buffers: reserved before anything is written, backed by transparent huge pages
// where the kernel offers them (madvise mode). The solver and the goal orders touch tens of MB
// per solve, and 4 KB page faults cost a one-shot 512^2 solve ~15 ms on the project's VM.
#include <cstddef>
#include <cstdint>
#include <vector>
#ifdef __linux__
#include <sys/mman.h>
#endif

namespace rabrl {

inline void AdviseHuge(void* data, std::size_t bytes) {
#ifdef __linux__
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t lo = (begin + kHuge - 1) & ~(kHuge - 1), hi = (begin + bytes) & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);  // a hint only
#else
  (void)data;
  (void)bytes;
#endif
}

// Gives v room for n elements before anything is written to it (huge pages, above).
template <class T>
void Reserve(std::vector<T>& v, std::size_t n) {
  if (v.capacity() >= n) return;
  std::vector<T> fresh;
  fresh.reserve(n);
  AdviseHuge(fresh.data(), n * sizeof(T));
  v.swap(fresh);
}

}  // namespace rabrl
