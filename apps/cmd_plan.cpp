#include <cstdio>

#include "cli_common.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/planner.h"
#include "rabrl/risk.h"

namespace rabrl::cli {

void AddPlan(CLI::App& root) {
  auto* app = root.add_subcommand("plan", "Plan an A* path on a costmap");
  static std::string map_path, weights, costmap, model, start, goal, out,
      name = "plan", uncertain = "lowest", risk = "rabrl";
  static double base = 2.0;
  app->add_option("--map", map_path, "Map file")->required();
  auto* w = app->add_option("--weights", weights, "Weights name=value,...");
  auto* c =
      app->add_option("--costmap", costmap, "Costmap .npy or .yaml written by `rabrl costmap`")
          ->excludes(w);
  app->add_option("--model", model, "model.json from `rabrl learn`")->excludes(w)->excludes(c);
  AddModelCostOptions(app, &uncertain, &risk);
  static CLI::Option* base_opt;
  base_opt = app->add_option("--base-cost", base, "Base cost")->check(CLI::PositiveNumber);
  app->add_option("--start", start, "Start x,y in world metres")->required();
  app->add_option("--goal", goal, "Goal x,y in world metres")->required();
  app->add_option("--out", out, "Path CSV to write");
  app->add_option("--name", name, "The path's name in the CSV")->capture_default_str();
  commands().push_back(
      {app, [] {
         const FeatureMap map = io::ReadMap(map_path);
         Costmap cm;
         if (!costmap.empty()) {
           cm = io::ReadCostmap(costmap);
           if (cm.width != map.width() || cm.height != map.height())
             throw Error(costmap + ": costmap size differs from the map's");
           cm.resolution = map.resolution();
           cm.origin = map.origin();
         } else if (!CostmapFromOptions(map, weights, model, base, base_opt->count() > 0, &cm,
                                        uncertain, risk)) {
           cm = UniformCostmap(map);
         }
         const Cell s = ParseCell(map, start, "--start"), g = ParseCell(map, goal, "--goal");
         // A path file holds at least two cells (evaluate and learn read it back).
         if (s == g)
           throw Error("--start and --goal are the same cell (col " + std::to_string(s.col) +
                       ", row " + std::to_string(s.row) + "): nothing to plan");
         const PlanResult plan = PlanPath(cm, s, g);
         if (!out.empty()) {
           io::WritePaths(out, map, {Demonstration{name, plan.cells}});
         }
         // YAML: one figure per key, its unit in the key or a comment.
         std::printf("length_m: %.6f\n", plan.length);
         std::printf(
             "cost: %.6f  # C(xi): sum over moves of length in cells x the entered cell's cost "
             "(costmap units; nats for a demonstrator at tau = 1)\n",
             PathCost(cm, plan.cells));
         std::printf("cells: %zu\nexpansions: %ld  # search nodes closed\n", plan.cells.size(),
                     plan.expansions);
         std::printf("fraction:");
         for (const auto& name : TerrainNames(map))
           std::printf(" %s=%.4f", name.c_str(), ClassFraction(map, plan.cells, name));
         std::printf("  # share of the path's cells on each class\n");
         return 0;
       }});
}

}  // namespace rabrl::cli
