// The lattice planner on a 1024^2 costmap, opposite corners, beside the grid A* baseline in the
// same process: `build/bench/lattice_bench [size] [runs]` (docs/benchmarks.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>

#include "rabrl/lattice_planner.h"
#include "rabrl/planner.h"

using namespace rabrl;

namespace {

// 8 x 8-cell blocks of cost 2 (half), 3, 5 or lethal (a tenth), from a fixed hash.
Costmap BlockCostmap(int n, int block) {
  Costmap cm;
  cm.width = cm.height = n;
  cm.resolution = 0.5;
  cm.cost.resize(static_cast<std::size_t>(n) * n);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      unsigned b =
          static_cast<unsigned>(r / block) * 7919u + static_cast<unsigned>(c / block) * 104729u;
      b = (b * 2654435761u) >> 13;
      const int k = static_cast<int>(b % 10);
      cm.cost[r * n + c] = k < 5 ? 2.0 : k < 8 ? 3.0 : k < 9 ? 5.0 : Costmap::kLethal;
    }
  for (int r = n - 8; r < n; ++r)  // free corners
    for (int c = 0; c < 8; ++c) cm.cost[r * n + c] = cm.cost[(n - 1 - r) * n + n - 1 - c] = 2.0;
  return cm;
}

double Best(int runs, const std::function<void()>& f) {
  double best = 1e300;
  for (int k = 0; k < runs; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 1024, runs = argc > 2 ? std::atoi(argv[2]) : 3;
  PrimitiveGeneratorOptions g;
  g.resolution = 0.5;
  g.turning_radius = 2.0;  // 4 cells, `plan`'s default
  const MotionPrimitiveSet set = GeneratePrimitives(g);
  std::printf("| costmap | planner | time (s, best of %d) | expansions | cost | length (m) |\n",
              runs);
  std::printf("|---|---|---|---|---|---|\n");
  for (const int block : {8, 1 << 20}) {
    const Costmap cm = BlockCostmap(n, block);
    const char* name = block == 8 ? "8x8 blocks, costs 2/3/5, 10% lethal" : "uniform cost 2";
    const Cell s{2, n - 3}, t{n - 3, 2};
    PlanResult grid;
    const double tg = Best(runs, [&] { grid = PlanPath(cm, s, t); });
    std::printf("| %s | grid A* (baseline) | %.3f | %ld | %.1f | %.1f |\n", name, tg,
                grid.expansions, PathCost(cm, grid.cells), grid.length);
    for (const double w : {1.0, 1.05}) {
      LatticePlannerOptions o;
      o.heuristic_weight = w;
      LatticePlanner lp(cm, set, o);
      LatticePlanResult r;
      const LatticePose a{(s.col + 0.5) * 0.5, (n - 1 - s.row + 0.5) * 0.5, 0.0};
      const LatticePose b{(t.col + 0.5) * 0.5, (n - 1 - t.row + 0.5) * 0.5, 0.0};
      const double tl = Best(runs, [&] { r = lp.Plan(a, b); });
      std::printf(
          "| %s | lattice, 16 headings, weight %.2f | %.3f (%.1fx grid) | %ld | %.1f | %.1f |\n",
          name, w, tl, tl / tg, r.expansions, r.cost, r.length);
    }
  }
  return 0;
}
