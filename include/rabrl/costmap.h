#pragma once
// A costmap from a weight vector (paper Sec. III-E, "costmap generation is a dot product"):
//   r(s) = w . phi(s),   cost(s) = r_max - r(s) + base,
// with r_max the largest reward over the map's free cells and base > 0, so the most preferred
// terrain costs `base` per cell length and obstacles are lethal (+infinity). These are exactly
// the robot model's move costs per unit length (docs/model.md).
#include <limits>
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl {

struct Costmap {
  int width = 0;
  int height = 0;
  double resolution = 1.0;
  Origin origin;
  std::vector<double> cost;  // per cell, row 0 = top; +inf = obstacle
  double base_cost = 2.0;
  double max_reward = 0.0;  // r_max

  static constexpr double kLethal = std::numeric_limits<double>::infinity();
  bool is_lethal(int cell) const { return cost[cell] == kLethal; }
  int index(Cell c) const { return c.row * width + c.col; }
  bool contains(Cell c) const {
    return c.col >= 0 && c.row >= 0 && c.col < width && c.row < height;
  }
  // Smallest and largest finite cost; {inf, -inf} when every cell is lethal.
  std::pair<double, double> finite_range() const;
};

// Cell rewards r(s) = w . phi(s) (obstacles get 0). `weights` has one entry per feature.
std::vector<double> CellRewards(const FeatureMap& map, const std::vector<double>& weights);

// Throws Error for a wrong number of weights, a non-finite weight, base <= 0 or a map without a
// free cell.
Costmap MakeCostmap(const FeatureMap& map, const std::vector<double>& weights,
                    double base_cost = 2.0);

// Unit costs on every free cell: planning on it gives the geometric shortest path.
Costmap UniformCostmap(const FeatureMap& map);

}  // namespace rabrl
