#include "rabrl/risk.h"

#include "rabrl/error.h"

namespace rabrl {

double Risk(const FeatureMap& map, const std::vector<int>& cells, const std::string& danger) {
  if (cells.empty()) throw Error("risk of an empty path");
  long hits = 0;
  if (map.has_labels()) {
    const int c = map.class_index(danger);
    if (c < 0) throw Error("the map has no class '" + danger + "'");
    for (int cell : cells) hits += map.label(cell) == c;
  } else {
    const int f = map.feature_index(danger);
    if (f < 0) throw Error("the map has no feature '" + danger + "'");
    for (int cell : cells) hits += map.feature(f, cell) > 0.5f;
  }
  return static_cast<double>(hits) / static_cast<double>(cells.size());
}

}  // namespace rabrl
