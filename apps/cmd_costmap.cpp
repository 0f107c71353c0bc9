#include <cstdio>

#include "cli_common.h"
#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::cli {

void AddCostmap(CLI::App& root) {
  auto* app =
      root.add_subcommand("costmap", "Write a ROS costmap (YAML+PGM), .npy and .png from weights");
  static std::string map_path, weights, model, out, uncertain = "lowest", risk = "rabrl";
  static double base = 2.0, footprint = 0.0;
  app->add_option("--map", map_path, "Map file")->required();
  auto* w = app->add_option("--weights", weights, "Weights, e.g. grass=-0.7,mud=-1.25,asphalt=1");
  AddModelCostOptions(app, &uncertain, &risk, &footprint);
  app->add_option("--model", model, "model.json written by `rabrl learn`")->excludes(w);
  static CLI::Option* base_opt;
  base_opt =
      app->add_option("--base-cost", base, "Cost of the most preferred terrain per cell length")
          ->check(CLI::PositiveNumber);
  app->add_option("--out", out, "Output prefix DIR/NAME (writes NAME.yaml/.pgm/.npy/.png)")
      ->required();
  commands().push_back({app, [] {
                          const FeatureMap map = io::ReadMap(map_path);
                          Costmap cm;
                          if (!CostmapFromOptions(map, weights, model, base, base_opt->count() > 0,
                                                  &cm, uncertain, risk))
                            throw Error("costmap needs --weights or --model");
                          if (footprint > 0) cm = FootprintCostmap(cm, footprint);
                          const auto files = io::WriteCostmap(cm, out);
                          const auto [lo, hi] = cm.finite_range();
                          std::printf("costmap: %s %s %s %s\n", files.yaml.c_str(),
                                      files.pgm.c_str(), files.npy.c_str(), files.png.c_str());
                          std::printf("cost range: %.6g .. %.6g per cell length (base %.6g)\n", lo,
                                      hi, cm.base_cost);
                          return 0;
                        }});
}

}  // namespace rabrl::cli
