#include <cstdio>

#include "cli_common.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/risk.h"

namespace rabrl::cli {

void AddEvaluate(CLI::App& root) {
  auto* app = root.add_subcommand(
      "evaluate", "Risk (fraction of path cells on a dangerous class) and length of a path");
  static std::string map_path, path, danger = "mud";
  app->add_option("--map", map_path, "Map file")->required();
  app->add_option("--path", path, "Path CSV (x,y columns; as written by `rabrl plan`)")->required();
  app->add_option("--danger", danger, "The dangerous class")->capture_default_str();
  commands().push_back({app, [] {
                          const FeatureMap map = io::ReadMap(map_path);
                          const auto paths = io::ReadPaths(path, map);
                          for (const auto& p : paths) {
                            std::printf("path: %s\nrisk: %.6f\nlength_m: %.6f\ncells: %zu\n",
                                        p.name.c_str(), Risk(map, p.cells, danger),
                                        PathLength(map, p.cells), p.cells.size());
                          }
                          return 0;
                        }});
}

}  // namespace rabrl::cli
