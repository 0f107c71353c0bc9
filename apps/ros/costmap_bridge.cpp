#include "costmap_bridge.h"

#include <cmath>
#include <sstream>

#include "../cli_common.h"
#include "rabrl/cost_distribution.h"
#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::ros_bridge {
namespace {

std::vector<TerrainClass> ParseLegend(const std::string& legend) {
  std::vector<TerrainClass> classes;
  std::stringstream ss(legend);
  for (std::string item; std::getline(ss, item, ',');) {
    TerrainClass c;
    const auto colon = item.find(':');
    c.name = item.substr(0, colon);
    if (colon != std::string::npos) {
      if (item.substr(colon + 1) != "obstacle")
        throw Error("~legend: '" + item + "': a class is NAME or NAME:obstacle");
      c.obstacle = true;
    }
    if (c.name.empty()) throw Error("~legend: an empty class name");
    classes.push_back(c);
  }
  if (classes.empty()) throw Error("~legend is empty: give the class names in id order");
  return classes;
}

}  // namespace

Result Compute(const Grid& grid, const Settings& s) {
  Result out;
  try {
    if (grid.width <= 0 || grid.height <= 0 ||
        static_cast<long>(grid.values.size()) != static_cast<long>(grid.width) * grid.height)
      throw Error("semantic grid: size and data disagree");
    std::vector<TerrainClass> classes = ParseLegend(s.legend);
    const int unknown = static_cast<int>(classes.size());
    classes.push_back({"unknown", {0, 0, 0}, true, -1});  // an obstacle for the planner
    // ROS rows from the bottom, rabrl's from the top.
    std::vector<int> labels(grid.values.size());
    for (int r = 0; r < grid.height; ++r)
      for (int c = 0; c < grid.width; ++c) {
        const int v = grid.values[static_cast<std::size_t>(r) * grid.width + c];
        if (v < -1 || v >= unknown)
          throw Error("semantic grid: cell (" + std::to_string(c) + ", " + std::to_string(r) +
                      ") from the origin has class id " + std::to_string(v) + ", the legend " +
                      std::to_string(unknown) + " classes");
        labels[static_cast<std::size_t>(grid.height - 1 - r) * grid.width + c] =
            v < 0 ? unknown : v;
      }
    const FeatureMap map =
        FeatureMap::FromLabels(grid.width, grid.height, grid.resolution,
                               {grid.origin_x, grid.origin_y, grid.origin_yaw}, classes, labels);
    Costmap cm;
    if (!cli::CostmapFromOptions(map, "", s.model, 2.0, false, &cm, s.uncertain, s.risk))
      throw Error("~model is empty: give the model.json from `rabrl learn`");
    const auto [lo, hi] = cm.finite_range();
    out.cost_min = lo;
    out.cost_max = hi;
    const Costmap h = CellEntropyMap(map, io::ReadModelEntropies(s.model, map.feature_names()));
    out.costmap.resize(labels.size());
    out.uncertainty.resize(labels.size());
    for (int r = 0; r < grid.height; ++r)
      for (int c = 0; c < grid.width; ++c) {
        const std::size_t ros = static_cast<std::size_t>(r) * grid.width + c;
        const int cell = (grid.height - 1 - r) * grid.width + c;
        if (labels[cell] == unknown) {
          out.costmap[ros] = out.uncertainty[ros] = -1;
          continue;
        }
        out.costmap[ros] = static_cast<std::int8_t>(io::CostToPgmValue(cm.cost[cell], lo, hi));
        out.uncertainty[ros] = static_cast<std::int8_t>(
            h.is_lethal(cell) ? 100 : 1 + static_cast<int>(std::lround(98.0 * h.cost[cell])));
      }
  } catch (const Error& e) {
    out.error = e.what();
  }
  return out;
}

}  // namespace rabrl::ros_bridge
