#pragma once
// The paper's risk (Eq. 16): Risk(xi) = (1/|xi|) sum over the path's cells of lambda(s), with
// lambda(s) = 1 when the cell has the dangerous class (label maps) or its feature > 0.5 (layered
// maps).
#include <string>
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl {

// Fraction of the cells that have class `name` (label maps) or feature `name` > 0.5 (layered
// maps). Throws Error when the map has no class or feature of that name.
double ClassFraction(const FeatureMap& map, const std::vector<int>& cells, const std::string& name);

// The paper's risk: ClassFraction of the dangerous class.
inline double Risk(const FeatureMap& map, const std::vector<int>& cells,
                   const std::string& danger) {
  return ClassFraction(map, cells, danger);
}

// Names of the terrain (non-obstacle) classes, or of the features of a layered map.
std::vector<std::string> TerrainNames(const FeatureMap& map);

}  // namespace rabrl
