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

// The cost a robot with a circular footprint of `radius` metres pays at each cell: the largest
// cost of the free cells whose centres lie within the radius of the cell's centre (the worst
// terrain under the robot, the way SBPL's x-y-theta lattice costs a footprint). Lethal cells stay
// lethal and are not spread (obstacle inflation is the planners' robot radius). radius 0 returns
// the costmap as it is; a negative or non-finite radius throws Error.
Costmap FootprintCostmap(const Costmap& costmap, double radius);

// What a costmap does with the uncertain terrain of a RABRL model (the features at
// H >= 1 - epsilon, which the paper's rule gives the lowest weight): kLowest leaves the costs as
// the weights make them (the paper); kLethal makes their cells obstacles; kInflate multiplies
// their cells' costs by `factor` (>= 1). A cell is the feature's when its value there is above
// 0.5 (on a label map: its class). `--uncertain lowest|lethal|inflate:K`.
enum class UncertainTerrain { kLowest, kLethal, kInflate };
struct UncertainPolicy {
  UncertainTerrain kind = UncertainTerrain::kLowest;
  double factor = 1.0;
};
// Parses "lowest", "lethal" or "inflate:K"; false (and *error) otherwise.
bool ParseUncertainPolicy(const std::string& text, UncertainPolicy* policy, std::string* error);
// Applies the policy to the features in `uncertain` (one flag per map feature). Throws Error when
// lethal leaves no free cell.
void ApplyUncertainPolicy(const FeatureMap& map, const std::vector<bool>& uncertain,
                          const UncertainPolicy& policy, Costmap* costmap);

}  // namespace rabrl
