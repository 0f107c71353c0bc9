#include <cstdio>

#include "cli_common.h"
#include "rabrl/io.h"

namespace rabrl::cli {

void AddInfo(CLI::App& root) {
  auto* app = root.add_subcommand("info", "Print a map's size, resolution, origin and classes");
  static std::string map_path;
  app->add_option("map", map_path, "Map file (.yaml or MovingAI .map)")->required();
  commands().push_back(
      {app, [] {
         const FeatureMap map = io::ReadMap(map_path);
         std::printf("map: %s\n", map_path.c_str());
         std::printf("size: %d x %d cells (%.6g x %.6g m)\n", map.width(), map.height(),
                     map.width() * map.resolution(), map.height() * map.resolution());
         std::printf("resolution: %.6g m/cell\n", map.resolution());
         std::printf("origin: [%.6g, %.6g, %.6g]  # x, y (m), yaw (rad) of the lower-left corner\n",
                     map.origin().x, map.origin().y, map.origin().yaw);
         std::printf("features:");
         for (const auto& f : map.feature_names()) std::printf(" %s", f.c_str());
         std::printf("\nfree cells: %d of %d\nclasses:\n", map.num_free_cells(), map.num_cells());
         const auto counts = map.class_cell_counts();
         for (std::size_t c = 0; c < counts.size(); ++c) {
           const bool obstacle =
               map.has_labels() ? map.classes()[c].obstacle : counts[c].first == "obstacle";
           std::printf("  %-16s %10ld cells%s\n", counts[c].first.c_str(), counts[c].second,
                       obstacle ? "  (obstacle)" : "");
         }
         return 0;
       }});
}

}  // namespace rabrl::cli
