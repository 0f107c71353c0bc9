#pragma once
// The paper's risk (Eq. 16): Risk(xi) = (1/|xi|) sum over the path's cells of lambda(s), with
// lambda(s) = 1 when the cell has the dangerous class (label maps) or its feature > 0.5 (layered
// maps).
#include <string>
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl {

// Throws Error when the map has no class or feature of that name.
double Risk(const FeatureMap& map, const std::vector<int>& cells, const std::string& danger);

}  // namespace rabrl
