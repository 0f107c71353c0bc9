#include "fork_join.h"

#include <omp.h>

#include <algorithm>

namespace rabrl {
namespace {

// Spins up to ~2,000 checks (a few microseconds) for `value` to leave `old`, then sleeps.
template <class T>
void AwaitChange(const std::atomic<T>& value, T old) {
  for (int k = 0; k < 2000; ++k) {
    if (value.load(std::memory_order_acquire) != old) return;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  while (value.load(std::memory_order_acquire) == old) value.wait(old, std::memory_order_acquire);
}

}  // namespace

ForkJoin::ForkJoin(int threads) {
  const int n = omp_in_parallel() ? 1 : std::max(1, threads);
  for (int me = 1; me < n; ++me) workers_.emplace_back([this, me] { Work(me); });
}

ForkJoin::~ForkJoin() {
  stop_.store(true, std::memory_order_release);
  epoch_.fetch_add(1, std::memory_order_acq_rel);
  epoch_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ForkJoin::Run(const std::function<void(int)>& task) {
  if (workers_.empty()) {
    task(0);
    return;
  }
  task_ = &task;
  running_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
  epoch_.fetch_add(1, std::memory_order_acq_rel);
  epoch_.notify_all();
  task(0);
  for (int left = running_.load(std::memory_order_acquire); left != 0;
       left = running_.load(std::memory_order_acquire))
    AwaitChange(running_, left);
}

void ForkJoin::Work(int me) {
  std::uint64_t seen = 0;
  for (;;) {
    AwaitChange(epoch_, seen);
    seen = epoch_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    (*task_)(me);
    if (running_.fetch_sub(1, std::memory_order_acq_rel) == 1) running_.notify_one();
  }
}

}  // namespace rabrl
