// The target-cell stopping rule against a solve converged to 1e-12 (docs/model.md, "Target
// cells"; docs/benchmarks.md, "The stopping rule"):
//   stopping_rule_study [MAPS [N]]   (default 24 maps of 512 x 512)
// Per map (test::BlockTerrain, 20% obstacles, seed 1..MAPS, the goal at the centre), 6 random
// free cells; per rationality tau and vector shape w, the weights tau w with base cost 2 tau:
//   whole  V at the 6 cells in the vector's cost order over the whole map (SolveBatchAtTargets);
//   corridor  the same in the cost order of the cells' corridor (MakeCorridorOrder, the
//             posterior's reach), where tau allows one.
// The reference is a full solve in the same order to tolerance 1e-12, so the figure is the
// stopping rule's error alone. Prints one line per (order, tau, shape): the solves, their mean
// and largest sweeps, and the largest error at a cell over its tol = max(tolerance,
// relative_tolerance |V|); and last the largest ratio overall.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "../tests/test_util.h"
#include "rabrl/robot_model.h"
#include "rabrl/soft_value_iteration.h"

namespace {
struct Tally {
  int solves = 0;
  long sweeps = 0;
  int most_sweeps = 0;
  double worst = 0.0;  // largest |error| / tol
};
}  // namespace

int main(int argc, char** argv) {
  using namespace rabrl;
  const int maps = argc > 1 ? std::atoi(argv[1]) : 24;
  const int n = argc > 2 ? std::atoi(argv[2]) : 512;
  const std::vector<double> taus = {2.82843, 8.0, 64.0};
  const std::vector<std::vector<double>> shapes = {{-1, -1, 1}, {0, -1, 1}, {-1, -2, 1}};
  std::map<std::tuple<std::string, double, int>, Tally> tally;
  double worst = 0.0;
  for (int seed = 1; seed <= maps; ++seed) {
    Rng rng(static_cast<std::uint64_t>(seed));
    const FeatureMap m = test::CentreGoalBlockMap(n, rng);
    SolverOptions tight;
    tight.tolerance = 1e-12;
    const RobotModel model(m, SolverOptions{}), reference(m, tight);
    const int goal = model.node(m.index(n / 2, n / 2));
    const auto geometric = model.Order(m.index(n / 2, n / 2));
    Rng pick(100 + static_cast<std::uint64_t>(seed));
    std::vector<int> cells;  // nodes: the orders below are other than the geometric one
    for (int p : test::RandomPositions(m, model.graph(), *geometric, pick, 6))
      cells.push_back(geometric->node_of_pos[p]);
    for (double tau : taus)
      for (int s = 0; s < static_cast<int>(shapes.size()); ++s) {
        std::vector<double> w;
        for (double x : shapes[s]) w.push_back(tau * x);
        const std::vector<double> base = {2.0 * tau};
        double kappa;
        const std::vector<double> cost = model.solver().RowCosts(w, &kappa, base[0]);
        // Whole map, then the corridor where tau allows one.
        const bool corridor = CorridorStretch(cost) <= model.options().corridor_stretch;
        for (int pass = 0; pass < (corridor ? 2 : 1); ++pass) {
          const std::string name = pass == 0 ? "whole" : "corridor";
          const std::shared_ptr<const GoalOrder> order =
              pass == 0 ? MakeGoalOrder(model.graph(), goal, cost)
                        : MakeCorridorOrder(model.graph(), goal, cells, cost,
                                            CorridorReachFor(cost, 30.0));
          std::vector<int> targets;
          for (int c : cells)
            if (order->pos_of_node[c] > 0) targets.push_back(order->pos_of_node[c]);
          if (targets.empty()) continue;
          std::vector<TargetValues> at;
          std::vector<SoftValues> exact;
          model.solver().SolveBatchAtTargets(order, {w}, targets, &at, &base);
          reference.solver().SolveBatch(order, {w}, &exact, nullptr, &base);
          Tally& t = tally[{name, tau, s}];
          ++t.solves;
          t.sweeps += at[0].summary.sweeps;
          t.most_sweeps = std::max(t.most_sweeps, at[0].summary.sweeps);
          for (std::size_t k = 0; k < targets.size(); ++k) {
            const double v = exact[0].ValueAtNode(order->node_of_pos[targets[k]]);
            const double tol = std::max(model.options().tolerance,
                                        model.options().relative_tolerance * std::abs(v));
            const double ratio = std::abs(at[0].values[k] - v) / tol;
            t.worst = std::max(t.worst, ratio);
            worst = std::max(worst, ratio);
          }
        }
      }
    std::fprintf(stderr, "map %d of %d done\n", seed, maps);
  }
  std::printf("order,tau,shape,solves,mean_sweeps,most_sweeps,worst_error_over_tol\n");
  for (const auto& [key, t] : tally) {
    const auto& [name, tau, s] = key;
    std::printf("%s,%.2f,(%g %g %g),%d,%.2f,%d,%.3g\n", name.c_str(), tau, shapes[s][0],
                shapes[s][1], shapes[s][2], t.solves, static_cast<double>(t.sweeps) / t.solves,
                t.most_sweeps, t.worst);
  }
  std::printf("worst error over tol: %.3g\n", worst);
  return 0;
}
