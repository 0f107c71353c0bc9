#pragma once
// The command line's memory policy for the whole process (not the library's: a program that
// links librabrl keeps its own allocator settings).
namespace rabrl::cli {

// Serves allocations up to 32 MiB from one heap that is grown in large steps, backed by
// transparent huge pages where the kernel offers them (madvise mode), and kept for reuse when
// freed. Why: a run touches tens of MB of fresh arrays once (the motion graph, the goal orders,
// each solve's buffers), and 4 KiB page faults cost ~10 us each on virtual machines: a third of
// a `rabrl likelihood` at 256^2 (docs/benchmarks.md). A hint only; without THP nothing changes.
void UseLargePageHeap();

}  // namespace rabrl::cli
