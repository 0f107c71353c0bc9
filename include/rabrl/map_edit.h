#pragma once
// Edits of a map for training and deployment (docs/ros.md): a training region, class
// remapping, another resolution. Core only; `rabrl crop` and `learn --region/--mask` use them.
#include <string>
#include <utility>
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl {

// The cells whose centres lie in the world rectangle [x0, x1] x [y0, y1] (metres, either corner
// order), as a map of their own: same classes or features, origin at the region's lower-left
// cell corner. Throws Error naming the rectangle when it holds no cell centre.
FeatureMap CropMap(const FeatureMap& map, double x0, double y0, double x1, double y1);

// The map with every cell outside the region (keep[i] false) an obstacle: on a label map a class
// "outside_region" (an obstacle) is added for them. keep has one entry per cell.
FeatureMap MaskMap(const FeatureMap& map, const std::vector<bool>& keep);

// Label maps: each rule (from, to) relabels the cells of class `from` as class `to` (which must
// exist; `from` then leaves the class list), or with `to` = "obstacle" makes `from` an obstacle
// class. Throws Error for an unknown class, a layered map, or rules that leave no free cell.
FeatureMap RemapClasses(const FeatureMap& map,
                        const std::vector<std::pair<std::string, std::string>>& rules);

// The same cells at another resolution (metres per cell, > 0), origin kept.
FeatureMap WithResolution(const FeatureMap& map, double resolution);

}  // namespace rabrl
