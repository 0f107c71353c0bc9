// The lattice planner on a 1024^2 costmap, opposite corners, beside the grid A* baseline in the
// same process; then reverse planning with 64 headings on an empty map, PAIRS random pose pairs
// (default 10): `build/bench/lattice_bench [size] [runs] [pairs]` (docs/benchmarks.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>

#include "rabrl/lattice_planner.h"
#include "rabrl/planner.h"
#include "rabrl/random.h"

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
  // Reverse: 64 headings, turns of up to 16, R = 1 m at 0.05 m (20 cells), an empty 400^2 map,
  // pose pairs 8 to 12 R apart at cell centres (the 64-heading test's setting), one at a time.
  const int pairs = argc > 3 ? std::atoi(argv[3]) : 10;
  const MotionPrimitiveSet set64 = GeneratePrimitives(
      {.turning_radius = 1.0, .resolution = 0.05, .num_headings = 64, .max_heading_change = 16});
  Costmap empty;
  empty.width = empty.height = 400;
  empty.resolution = 0.05;
  empty.cost.assign(400 * 400, 1.0);
  LatticePlannerOptions o;
  o.allow_reverse = true;
  LatticePlanner lp(empty, set64, o);
  Rng rng(23);
  long expansions = 0;
  double seconds = 0.0, length = 0.0;
  for (int k = 0; k < pairs;) {
    auto pose = [&] {
      return LatticePose{(50 + static_cast<double>(rng.below(300)) + 0.5) * 0.05,
                         (50 + static_cast<double>(rng.below(300)) + 0.5) * 0.05,
                         set64.heading_angles[rng.below(64)]};
    };
    const LatticePose a = pose(), b = pose();
    const double d = std::hypot(a.x - b.x, a.y - b.y);
    if (d < 8.0 || d > 12.0) continue;
    LatticePlanResult res;
    seconds += Best(1, [&] { res = lp.Plan(a, b); });
    expansions += res.expansions;
    length += res.length;
    ++k;
  }
  std::printf(
      "\n| reverse, 64 headings, R = 20 cells, empty 400^2 | pairs | time (s, total) | "
      "expansions | length (m, total) |\n|---|---|---|---|---|\n");
  std::printf("| lattice, weight 1.00 | %d | %.3f | %ld | %.3f |\n", pairs, seconds, expansions,
              length);
  return 0;
}
