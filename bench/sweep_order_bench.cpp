// The posterior's batched solves against map size, in the geometric and in the cost orders
// (SolverOptions::sweep_order; docs/benchmarks.md):
//   sweep_order_bench [THREADS [SIZES...]]   (default 2 threads, 512 1024 2048)
// bench/random_terrain.h's terrain (8 x 8 blocks of grass, mud, asphalt; 20% obstacles,
// seed 42), 5 demonstrations sampled from w = (-1, -2, 0.5) between seeded random cells, the 64
// vectors of W^3, W = {-2, -1, 0, 1}: EvaluateBatch, V at the starts (the learn workload without
// the gauge and tau). Prints per size and order the sweeps per solve, the orders built, the
// seconds, and the largest difference of a log-likelihood between the two orders.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "rabrl/random.h"
#include "rabrl/robot_model.h"
#include "random_terrain.h"

int main(int argc, char** argv) {
  const int threads = argc > 1 ? std::atoi(argv[1]) : 2;
  std::vector<int> sizes;
  for (int k = 2; k < argc; ++k) sizes.push_back(std::atoi(argv[k]));
  if (sizes.empty()) sizes = {512, 1024, 2048};
  std::vector<std::vector<double>> ws;
  for (int a = -2; a <= 1; ++a)
    for (int b = -2; b <= 1; ++b)
      for (int c = -2; c <= 1; ++c) ws.push_back({double(a), double(b), double(c)});
  std::printf("size,order,sweeps_per_solve,orders,seconds,max_loglik_diff\n");
  for (int n : sizes) {
    const rabrl::FeatureMap map = rabrl::bench::RandomTerrain(n, 42);
    const rabrl::RobotModel sampler(map, rabrl::SolverOptions{});
    const auto demos = rabrl::bench::FiveDemos(map, sampler);
    std::vector<std::vector<double>> first;
    for (auto order : {rabrl::SweepOrder::kGeometric, rabrl::SweepOrder::kCost}) {
      rabrl::SolverOptions o;
      o.sweep_order = order;
      const rabrl::RobotModel model(map, o);
      const auto t0 = std::chrono::steady_clock::now();
      const auto ev =
          rabrl::EvaluateBatch(model, ws, demos, rabrl::BatchQuantity::kLogLikelihood, threads);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      double diff = 0.0;
      if (first.empty())
        first = ev.log_likelihood;
      else
        for (std::size_t i = 0; i < ws.size(); ++i)
          for (std::size_t j = 0; j < demos.size(); ++j)
            diff = std::max(diff, std::abs(ev.log_likelihood[i][j] - first[i][j]));
      std::printf("%d,%s,%.1f,%ld,%.2f,%.2e\n", n, rabrl::SweepOrderToString(order),
                  static_cast<double>(ev.sweeps) / ev.solves, ev.orders, s, diff);
      std::fflush(stdout);
    }
  }
  return 0;
}
