#include "process_memory.h"

#include <cstdint>
#include <cstdlib>

#ifdef __GLIBC__
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace rabrl::cli {

void UseLargePageHeap() {
#ifdef __GLIBC__
  constexpr std::size_t kMiB = std::size_t{1} << 20;
  // The heap grows by 256 MiB of address space at a time (pages are touched only when used);
  // blocks up to 32 MiB (glibc's largest threshold) come from it; freed memory is kept.
  if (!mallopt(M_MMAP_THRESHOLD, 32 * kMiB) || !mallopt(M_TRIM_THRESHOLD, 1024 * kMiB) ||
      !mallopt(M_TOP_PAD, 256 * kMiB))
    return;
  // One block that the heap cannot hold yet makes it grow now; the grown range is advised and
  // the block given back to the heap.
  void* block = std::malloc(kMiB);
  if (!block) return;
  const auto lo = reinterpret_cast<std::uintptr_t>(block);
  const auto hi = reinterpret_cast<std::uintptr_t>(sbrk(0));
  constexpr std::uintptr_t kHuge = 2 * kMiB;
  const std::uintptr_t first = (lo + kHuge - 1) & ~(kHuge - 1), last = hi & ~(kHuge - 1);
  if (hi != static_cast<std::uintptr_t>(-1) && last > first)
    madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  std::free(block);
#endif
}

}  // namespace rabrl::cli
