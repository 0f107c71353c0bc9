#include "rabrl/feature_map.h"

#include <cmath>
#include <cstdio>
#include <unordered_set>

#include "rabrl/error.h"

namespace rabrl {

FeatureMap::FeatureMap(int width, int height, double resolution, Origin origin,
                       std::vector<std::string> feature_names)
    : width_(width),
      height_(height),
      resolution_(resolution),
      origin_(origin),
      feature_names_(std::move(feature_names)) {
  if (width <= 0 || height <= 0) throw Error("map size must be positive");
  if (!(resolution > 0.0) || !std::isfinite(resolution))
    throw Error("map resolution must be a positive finite number");
  if (!std::isfinite(origin.x) || !std::isfinite(origin.y))
    throw Error("map origin must be finite");
  if (origin.yaw != 0.0) throw Error("map origin yaw must be 0 (rotated maps are not supported)");
  layers_.assign(feature_names_.size(), std::vector<float>(num_cells(), 0.0f));
  obstacle_.assign(num_cells(), 0);
  std::unordered_set<std::string> seen;
  for (std::size_t f = 0; f < feature_names_.size(); ++f) {
    if (!seen.insert(feature_names_[f]).second)
      throw Error("feature '" + feature_names_[f] + "' is declared twice");
    classes_.push_back({feature_names_[f], {0, 0, 0}, false, static_cast<int>(f)});
  }
}

FeatureMap FeatureMap::FromLabels(int width, int height, double resolution, Origin origin,
                                  std::vector<TerrainClass> classes, std::vector<int> labels) {
  std::vector<std::string> features;
  std::unordered_set<std::string> names;  // O(N), not O(N^2): legends may hold many classes
  for (auto& c : classes) {
    if (!names.insert(c.name).second) throw Error("class '" + c.name + "' is declared twice");
    c.feature = c.obstacle ? -1 : static_cast<int>(features.size());
    if (!c.obstacle) features.push_back(c.name);
  }
  FeatureMap map(width, height, resolution, origin, features);
  map.classes_ = std::move(classes);
  if (static_cast<int>(labels.size()) != map.num_cells()) throw Error("label count != cell count");
  map.labels_.assign(map.num_cells(), -1);
  for (int i = 0; i < map.num_cells(); ++i) map.set_label(i, labels[i]);
  return map;
}

int FeatureMap::feature_index(std::string_view name) const {
  for (std::size_t f = 0; f < feature_names_.size(); ++f)
    if (feature_names_[f] == name) return static_cast<int>(f);
  return -1;
}

int FeatureMap::class_index(std::string_view name) const {
  for (std::size_t c = 0; c < classes_.size(); ++c)
    if (classes_[c].name == name) return static_cast<int>(c);
  return -1;
}

std::optional<Cell> FeatureMap::world_to_cell(double x, double y) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
  const double fx = std::floor((x - origin_.x) / resolution_);
  const double fy = std::floor((y - origin_.y) / resolution_);
  if (fx < 0 || fy < 0 || fx >= width_ || fy >= height_) return std::nullopt;
  return Cell{static_cast<int>(fx), height_ - 1 - static_cast<int>(fy)};
}

std::array<double, 2> FeatureMap::cell_to_world(Cell c) const {
  return {origin_.x + (c.col + 0.5) * resolution_,
          origin_.y + (height_ - 1 - c.row + 0.5) * resolution_};
}

int FeatureMap::num_free_cells() const {
  int n = 0;
  for (auto o : obstacle_) n += o == 0;
  return n;
}

void FeatureMap::set_label(int cell, int class_id) {
  if (labels_.empty()) throw Error("set_label on a map without labels");
  if (class_id < 0 || class_id >= static_cast<int>(classes_.size()))
    throw Error("class id " + std::to_string(class_id) + " out of range");
  const int old = labels_[cell];
  if (old >= 0 && classes_[old].feature >= 0) layers_[classes_[old].feature][cell] = 0.0f;
  labels_[cell] = class_id;
  const TerrainClass& c = classes_[class_id];
  obstacle_[cell] = c.obstacle ? 1 : 0;
  if (c.feature >= 0) layers_[c.feature][cell] = 1.0f;
}

std::vector<std::pair<std::string, long>> FeatureMap::class_cell_counts() const {
  std::vector<std::pair<std::string, long>> out;
  if (has_labels()) {
    std::vector<long> n(classes_.size(), 0);
    for (int l : labels_) ++n[l];
    for (std::size_t c = 0; c < classes_.size(); ++c) out.emplace_back(classes_[c].name, n[c]);
    return out;
  }
  for (int f = 0; f < num_features(); ++f) {
    long n = 0;
    for (int i = 0; i < num_cells(); ++i) n += !is_obstacle(i) && layers_[f][i] > 0.5f;
    out.emplace_back(feature_names_[f], n);
  }
  out.emplace_back("obstacle", num_cells() - num_free_cells());
  return out;
}

FeatureMap SelectFeatures(const FeatureMap& full, const std::vector<std::string>& names) {
  for (const auto& f : names)
    if (full.feature_index(f) < 0) throw Error("--features: the map has no feature '" + f + "'");
  FeatureMap map(full.width(), full.height(), full.resolution(), full.origin(), names);
  for (int i = 0; i < full.num_cells(); ++i) {
    map.set_obstacle(i, full.is_obstacle(i));
    for (std::size_t k = 0; k < names.size(); ++k)
      map.set_feature(static_cast<int>(k), i, full.feature(full.feature_index(names[k]), i));
  }
  return map;
}

std::string CellName(double x, double y, Cell c) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "(x %.6g, y %.6g m; col %d, row %d from the top)", x, y, c.col,
                c.row);
  return buf;
}

std::string CellName(const FeatureMap& map, Cell c) {
  const auto xy = map.cell_to_world(c);
  return CellName(xy[0], xy[1], c);
}

}  // namespace rabrl
