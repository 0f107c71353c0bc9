#include "rabrl/risk.h"

#include "rabrl/error.h"

namespace rabrl {

double ClassFraction(const FeatureMap& map, const std::vector<int>& cells,
                     const std::string& name) {
  if (cells.empty()) throw Error("class fraction of an empty path");
  long hits = 0;
  if (map.has_labels()) {
    const int c = map.class_index(name);
    if (c < 0) throw Error("the map has no class '" + name + "'");
    for (int cell : cells) hits += map.label(cell) == c;
  } else {
    const int f = map.feature_index(name);
    if (f < 0) throw Error("the map has no feature '" + name + "'");
    for (int cell : cells) hits += map.feature(f, cell) > 0.5f;
  }
  return static_cast<double>(hits) / static_cast<double>(cells.size());
}

std::vector<std::string> TerrainNames(const FeatureMap& map) {
  if (!map.has_labels()) return map.feature_names();
  std::vector<std::string> names;
  for (const auto& c : map.classes())
    if (!c.obstacle) names.push_back(c.name);
  return names;
}

}  // namespace rabrl
