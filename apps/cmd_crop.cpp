// `rabrl crop`: a map edited for training or deployment, written as a map (docs/ros.md).
#include <cstdio>

#include "cli_common.h"
#include "rabrl/io.h"

namespace rabrl::cli {

void AddCrop(CLI::App& root) {
  auto* app = root.add_subcommand(
      "crop", "Write a map cropped to a region, masked, with classes remapped or resized");
  static std::string map_path, out;
  static MapEditFlags flags;
  app->add_option("--map", map_path, "Map file")->required();
  AddMapEditOptions(app, &flags);
  app->add_option("--out", out, "Output prefix DIR/NAME (NAME.yaml and its images)")->required();
  commands().push_back({app, [] {
                          const FeatureMap map =
                              ApplyMapEdits(io::ReadMap(map_path), map_path, flags);
                          io::WriteMap(map, out);
                          std::printf("map: %s.yaml\nsize: %d x %d cells\nresolution: %g  # m\n",
                                      out.c_str(), map.width(), map.height(), map.resolution());
                          std::printf("origin: [%g, %g, %g]  # x, y (m), yaw (rad)\n",
                                      map.origin().x, map.origin().y, map.origin().yaw);
                          std::printf("free_cells: %d\n", map.num_free_cells());
                          return 0;
                        }});
}

}  // namespace rabrl::cli
