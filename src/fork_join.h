#pragma once
// A fixed team of threads for fine-grained fork-join work: one solve's position ranges, a
// sweep (~0.1-1 ms) at a time. Why not an OpenMP region per sweep: libgomp's idle workers spin
// for ~300,000 iterations after each region, and on a shared 2-core machine that spinning
// made a `rabrl likelihood` at 256^2 take 100-230 ms instead of 62-70 ms (the same work with
// OMP_WAIT_POLICY=passive; docs/benchmarks.md). Here a worker spins for a few microseconds,
// then sleeps on a futex (std::atomic::wait). Inside an OpenMP parallel region the team is the
// caller alone (no oversubscription), like OpenMP's nested regions.
#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

namespace rabrl {

class ForkJoin {
 public:
  // threads - 1 workers (none for threads <= 1 or inside an OpenMP parallel region).
  explicit ForkJoin(int threads);
  ~ForkJoin();
  ForkJoin(const ForkJoin&) = delete;
  ForkJoin& operator=(const ForkJoin&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }
  // Runs task(me) for every me in [0, size()) at once (the caller is 0) and returns when all
  // have returned. task must not throw.
  void Run(const std::function<void(int)>& task);
  // body(k) for every k in [0, count), dealt round-robin to the team (k to thread k % size()).
  template <class Body>
  void Deal(int count, const Body& body) {
    Run([&](int me) {
      for (int k = me; k < count; k += size()) body(k);
    });
  }
  // body(p) for every p in [begin, end), in size() contiguous chunks.
  template <class Body>
  void ParallelFor(int begin, int end, const Body& body) {
    const long count = end - begin, parts = size();
    Run([&](int me) {
      const int lo = begin + static_cast<int>(count * me / parts);
      const int hi = begin + static_cast<int>(count * (me + 1) / parts);
      for (int p = lo; p < hi; ++p) body(p);
    });
  }

 private:
  void Work(int me);

  std::vector<std::thread> workers_;
  const std::function<void(int)>* task_ = nullptr;
  std::atomic<std::uint64_t> epoch_{0};  // one step per Run; odd/even does not matter
  std::atomic<int> running_{0};          // workers still in the current task
  std::atomic<bool> stop_{false};
};

}  // namespace rabrl
