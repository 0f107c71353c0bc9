#include <cstdio>

#include "cli_common.h"
#include "rabrl/cost_distribution.h"
#include "rabrl/io.h"

namespace rabrl::cli {

void AddUncertainty(CLI::App& root) {
  auto* app = root.add_subcommand(
      "uncertainty",
      "Write uncertainty maps of a RABRL model: each cell's cost sd and its terrain's entropy");
  static std::string map_path, model, out;
  app->add_option("--map", map_path, "Map file")->required();
  app->add_option("--model", model, "model.json from `rabrl learn` (posterior.csv beside it)")
      ->required();
  app->add_option("--out", out,
                  "Output prefix DIR/NAME: NAME_std.* and NAME_entropy.* (.yaml/.pgm/.npy/.png)")
      ->required();
  commands().push_back(
      {app, [] {
         const FeatureMap map = io::ReadMap(map_path);
         const io::ModelWeights m = io::ReadModelWeights(model);
         const std::vector<double> entropy = io::ReadModelEntropies(model, map.feature_names());
         std::vector<std::vector<double>> vectors;
         std::vector<double> posterior;
         PosteriorForMap(model, map, &vectors, &posterior);
         const Costmap sd = PosteriorCostStd(map, vectors, posterior, m.base_cost);
         const Costmap h = CellEntropyMap(map, entropy);
         io::OutputBatch batch;  // both sets or neither
         const auto fs = io::WriteCostmap(sd, out + "_std");
         const auto fh = io::WriteCostmap(h, out + "_entropy");
         batch.Commit();
         const auto [slo, shi] = sd.finite_range();
         const auto [hlo, hhi] = h.finite_range();
         std::printf("std: %s %s %s %s\n", fs.yaml.c_str(), fs.pgm.c_str(), fs.npy.c_str(),
                     fs.png.c_str());
         std::printf(
             "std_range: %.6g .. %.6g  # posterior sd of the cell's "
             "cost, costmap units per cell length\n",
             slo, shi);
         std::printf("entropy: %s %s %s %s\n", fh.yaml.c_str(), fh.pgm.c_str(), fh.npy.c_str(),
                     fh.png.c_str());
         std::printf("entropy_range: %.6g .. %.6g  # normalized, 0..1\n", hlo, hhi);
         return 0;
       }});
}

}  // namespace rabrl::cli
