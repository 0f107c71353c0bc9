#include "rabrl/costmap.h"

#include <cmath>

#include "rabrl/error.h"

namespace rabrl {

std::pair<double, double> Costmap::finite_range() const {
  double lo = kLethal, hi = -kLethal;
  for (double c : cost)
    if (c != kLethal) {
      lo = std::min(lo, c);
      hi = std::max(hi, c);
    }
  return {lo, hi};
}

std::vector<double> CellRewards(const FeatureMap& map, const std::vector<double>& weights) {
  if (static_cast<int>(weights.size()) != map.num_features())
    throw Error("expected " + std::to_string(map.num_features()) + " weights, got " +
                std::to_string(weights.size()));
  for (std::size_t f = 0; f < weights.size(); ++f)
    if (!std::isfinite(weights[f]))
      throw Error("weight of '" + map.feature_names()[f] + "' is not a finite number");
  std::vector<double> r(map.num_cells(), 0.0);
  for (int f = 0; f < map.num_features(); ++f) {
    if (weights[f] == 0.0) continue;
    const auto& layer = map.layer(f);
    for (int i = 0; i < map.num_cells(); ++i) r[i] += weights[f] * layer[i];
  }
  for (int i = 0; i < map.num_cells(); ++i)
    if (map.is_obstacle(i)) r[i] = 0.0;
  return r;
}

Costmap MakeCostmap(const FeatureMap& map, const std::vector<double>& weights, double base_cost) {
  if (!(base_cost > 0.0) || !std::isfinite(base_cost))
    throw Error("base cost must be a positive finite number");
  const std::vector<double> r = CellRewards(map, weights);
  double r_max = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < map.num_cells(); ++i)
    if (!map.is_obstacle(i)) r_max = std::max(r_max, r[i]);
  if (!std::isfinite(r_max)) throw Error("the map has no free cell");
  Costmap cm{map.width(), map.height(), map.resolution(), map.origin(), {}, base_cost, r_max};
  cm.cost.resize(map.num_cells());
  for (int i = 0; i < map.num_cells(); ++i) {
    cm.cost[i] = map.is_obstacle(i) ? Costmap::kLethal : r_max - r[i] + base_cost;
    // A free cell's cost overflowing (weights near 1e308) would read as an obstacle.
    if (!map.is_obstacle(i) && !std::isfinite(cm.cost[i]))
      throw Error("the cost of free cell (col " + std::to_string(i % map.width()) + ", row " +
                  std::to_string(i / map.width()) +
                  ") is not a finite number: the weights' spread is too large");
  }
  return cm;
}

Costmap UniformCostmap(const FeatureMap& map) {
  Costmap cm{map.width(), map.height(), map.resolution(), map.origin(), {}, 1.0, 0.0};
  cm.cost.resize(map.num_cells());
  for (int i = 0; i < map.num_cells(); ++i)
    cm.cost[i] = map.is_obstacle(i) ? Costmap::kLethal : 1.0;
  return cm;
}

}  // namespace rabrl
