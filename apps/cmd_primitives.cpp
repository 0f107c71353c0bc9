#include <cstdio>

#include "cli_common.h"
#include "rabrl/io.h"
#include "rabrl/motion_primitives.h"

namespace rabrl::cli {

void AddPrimitives(CLI::App& root) {
  auto* app = root.add_subcommand(
      "primitives", "Generate lattice motion primitives (nav2 Smac Planner JSON) for a car");
  static PrimitiveGeneratorOptions o;
  static std::string out;
  app->add_option("--turning-radius", o.turning_radius, "Minimum turning radius, metres")
      ->required();
  app->add_option("--resolution", o.resolution, "Grid resolution, metres per cell")->required();
  app->add_option("--headings", o.num_headings, "Number of headings (a multiple of 8)")
      ->capture_default_str();
  app->add_option("--max-heading-change", o.max_heading_change,
                  "Largest heading change of one turn, in headings")
      ->capture_default_str();
  app->add_option("--pose-spacing", o.pose_spacing, "Pose spacing along a primitive, cells")
      ->capture_default_str();
  app->add_flag("--reverse", o.allow_reverse,
                "The primitives may be driven backwards (rabrl's allow_reverse key)");
  app->add_option("--out", out, "JSON file to write")->required();
  commands().push_back({app, [] {
                          const MotionPrimitiveSet set = GeneratePrimitives(o);
                          io::WritePrimitives(out, set);
                          std::printf(
                              "primitives: %zu\nheadings: %d\nturning_radius_m: %g\n"
                              "resolution_m: %g\nreverse: %s\n",
                              set.primitives.size(), set.num_headings(), set.turning_radius,
                              set.grid_resolution, set.allow_reverse ? "true" : "false");
                          return 0;
                        }});
}

}  // namespace rabrl::cli
