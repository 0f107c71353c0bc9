#include <cstdio>

#include "cli_common.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/planner.h"

namespace rabrl::cli {

// Fraction of the path's cells on each class (label maps) or feature (> 0.5).
std::vector<std::pair<std::string, double>> ClassFractions(const FeatureMap& map,
                                                            const std::vector<int>& cells) {
  std::vector<std::pair<std::string, double>> out;
  const double n = static_cast<double>(cells.size());
  if (map.has_labels()) {
    for (std::size_t c = 0; c < map.classes().size(); ++c) {
      long k = 0;
      for (int cell : cells) k += map.label(cell) == static_cast<int>(c);
      if (!map.classes()[c].obstacle) out.emplace_back(map.classes()[c].name, k / n);
    }
  } else {
    for (int f = 0; f < map.num_features(); ++f) {
      long k = 0;
      for (int cell : cells) k += map.feature(f, cell) > 0.5f;
      out.emplace_back(map.feature_names()[f], k / n);
    }
  }
  return out;
}

void AddPlan(CLI::App& root) {
  auto* app = root.add_subcommand("plan", "Plan an A* path on a costmap");
  static std::string map_path, weights, costmap, model, start, goal, out;
  static double base = 2.0;
  app->add_option("--map", map_path, "Map file")->required();
  auto* w = app->add_option("--weights", weights, "Weights name=value,...");
  auto* c = app->add_option("--costmap", costmap, "Costmap .npy or .yaml written by `rabrl costmap`")->excludes(w);
  app->add_option("--model", model, "model.json from `rabrl learn`")->excludes(w)->excludes(c);
  static CLI::Option* base_opt;
  base_opt = app->add_option("--base-cost", base, "Base cost")->check(CLI::PositiveNumber);
  app->add_option("--start", start, "Start x,y in world metres")->required();
  app->add_option("--goal", goal, "Goal x,y in world metres")->required();
  app->add_option("--out", out, "Path CSV to write");
  commands().push_back({app, [] {
    const FeatureMap map = io::ReadMap(map_path);
    Costmap cm;
    if (!costmap.empty()) {
      cm = io::ReadCostmap(costmap);
      if (cm.width != map.width() || cm.height != map.height())
        throw Error(costmap + ": costmap size differs from the map's");
      cm.resolution = map.resolution();
      cm.origin = map.origin();
    } else if (!model.empty()) {
      const auto m = io::ReadModelWeights(model);
      cm = MakeCostmap(map, io::WeightsForMap(m, map, model), base_opt->count() ? base : m.base_cost);
    } else if (!weights.empty()) {
      cm = MakeCostmap(map, io::ParseNamedValues(weights, map.feature_names(), "--weights"), base);
    } else {
      cm = UniformCostmap(map);
    }
    const Cell s = ParseCell(map, start, "--start"), g = ParseCell(map, goal, "--goal");
    const PlanResult plan = PlanPath(cm, s, g);
    if (!out.empty()) {
      io::MakeDirs(io::DirName(out));
      io::WritePaths(out, map, {Demonstration{"plan", plan.cells}});
    }
    std::printf("length_m: %.6f\ncost: %.6f\ncells: %zu\nexpansions: %ld\n", plan.length,
                plan.cost, plan.cells.size(), plan.expansions);
    std::printf("fraction:");
    for (const auto& [name, frac] : ClassFractions(map, plan.cells))
      std::printf(" %s=%.4f", name.c_str(), frac);
    std::printf("\n");
    return 0;
  }});
}

}  // namespace rabrl::cli
