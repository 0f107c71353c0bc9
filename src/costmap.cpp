#include "rabrl/costmap.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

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
      throw Error("the cost of free cell " + CellName(map, map.cell(i)) +
                  " is not a finite number: the weights' spread is too large");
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

Costmap FootprintCostmap(const Costmap& cm, double radius) {
  if (!(radius >= 0.0) || !std::isfinite(radius))
    throw Error("footprint radius must be a non-negative number of metres");
  const double r = radius / cm.resolution;  // in cells
  const int reach = static_cast<int>(std::floor(r + 1e-9));
  std::vector<Cell> disc;  // offsets (col, row) of the cells whose centres are within r
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx)
      if (dx * dx + dy * dy <= r * r + 1e-9) disc.push_back({dx, dy});
  Costmap out = cm;
  for (int row = 0; row < cm.height; ++row)
    for (int col = 0; col < cm.width; ++col) {
      const int i = cm.index({col, row});
      if (cm.is_lethal(i)) continue;
      double worst = cm.cost[i];
      for (const Cell& d : disc) {
        const Cell c{col + d.col, row + d.row};
        if (!cm.contains(c) || cm.is_lethal(cm.index(c))) continue;
        worst = std::max(worst, cm.cost[cm.index(c)]);
      }
      out.cost[i] = worst;
    }
  return out;
}

bool ParseUncertainPolicy(const std::string& text, UncertainPolicy* policy, std::string* error) {
  if (text == "lowest" || text == "lethal") {
    *policy = {text == "lowest" ? UncertainTerrain::kLowest : UncertainTerrain::kLethal, 1.0};
    return true;
  }
  if (text.rfind("inflate:", 0) == 0) {
    char* end = nullptr;
    const double k = std::strtod(text.c_str() + 8, &end);
    if (end && *end == '\0' && end != text.c_str() + 8 && std::isfinite(k) && k >= 1.0) {
      *policy = {UncertainTerrain::kInflate, k};
      return true;
    }
  }
  if (error) *error = "expected lowest, lethal or inflate:K with K >= 1, got '" + text + "'";
  return false;
}

void ApplyUncertainPolicy(const FeatureMap& map, const std::vector<bool>& uncertain,
                          const UncertainPolicy& policy, Costmap* cm) {
  if (policy.kind == UncertainTerrain::kLowest) return;
  if (static_cast<int>(uncertain.size()) != map.num_features())
    throw Error("uncertain terrain: one flag per feature expected");
  bool any_free = false;
  for (int i = 0; i < map.num_cells(); ++i) {
    if (map.is_obstacle(i)) continue;
    bool hit = false;
    for (int k = 0; k < map.num_features() && !hit; ++k)
      hit = uncertain[k] && map.feature(k, i) > 0.5f;
    if (hit) {
      cm->cost[i] =
          policy.kind == UncertainTerrain::kLethal ? Costmap::kLethal : cm->cost[i] * policy.factor;
      if (!std::isfinite(cm->cost[i]) && policy.kind == UncertainTerrain::kInflate)
        throw Error("uncertain terrain: inflate:" + std::to_string(policy.factor) +
                    " makes a cost overflow");
    }
    any_free = any_free || cm->cost[i] != Costmap::kLethal;
  }
  if (!any_free) throw Error("uncertain terrain: lethal leaves no free cell");
}

}  // namespace rabrl
