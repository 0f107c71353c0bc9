#include "rabrl/map_edit.h"

#include <algorithm>
#include <cmath>

#include "rabrl/error.h"

namespace rabrl {
namespace {

// A copy of `map` over the cells [c0, c1) x [r0, r1) (rows from the top) with `origin`.
FeatureMap SubMap(const FeatureMap& map, int c0, int r0, int c1, int r1, double resolution,
                  Origin origin) {
  const int w = c1 - c0, h = r1 - r0;
  if (map.has_labels()) {
    std::vector<int> labels(static_cast<std::size_t>(w) * h);
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c)
        labels[static_cast<std::size_t>(r) * w + c] = map.label(map.index(c0 + c, r0 + r));
    return FeatureMap::FromLabels(w, h, resolution, origin, map.classes(), std::move(labels));
  }
  FeatureMap out(w, h, resolution, origin, map.feature_names());
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const int from = map.index(c0 + c, r0 + r), to = out.index(c, r);
      for (int f = 0; f < map.num_features(); ++f) out.set_feature(f, to, map.feature(f, from));
      out.set_obstacle(to, map.is_obstacle(from));
    }
  return out;
}

}  // namespace

FeatureMap CropMap(const FeatureMap& map, double x0, double y0, double x1, double y1) {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1))
    throw Error("--region: corners must be finite numbers");
  if (x1 < x0) std::swap(x0, x1);
  if (y1 < y0) std::swap(y0, y1);
  const double res = map.resolution();
  const Origin& o = map.origin();
  // Columns whose centre x = o.x + (c + 0.5) res lies in [x0, x1]; likewise rows from the bottom.
  const int c0 = std::max(0, static_cast<int>(std::ceil((x0 - o.x) / res - 0.5)));
  const int c1 = std::min(map.width(), static_cast<int>(std::floor((x1 - o.x) / res - 0.5)) + 1);
  const int b0 = std::max(0, static_cast<int>(std::ceil((y0 - o.y) / res - 0.5)));
  const int b1 = std::min(map.height(), static_cast<int>(std::floor((y1 - o.y) / res - 0.5)) + 1);
  if (c1 <= c0 || b1 <= b0)
    throw Error("--region " + std::to_string(x0) + "," + std::to_string(y0) + "," +
                std::to_string(x1) + "," + std::to_string(y1) + " holds no cell centre of the map");
  // Rows from the top: bottom row index b is row height - 1 - b.
  const int r0 = map.height() - b1, r1 = map.height() - b0;
  return SubMap(map, c0, r0, c1, r1, res, {o.x + c0 * res, o.y + b0 * res, o.yaw});
}

FeatureMap MaskMap(const FeatureMap& map, const std::vector<bool>& keep) {
  if (static_cast<int>(keep.size()) != map.num_cells())
    throw Error("the mask has " + std::to_string(keep.size()) + " cells, the map " +
                std::to_string(map.num_cells()));
  if (map.has_labels()) {
    std::vector<TerrainClass> classes = map.classes();
    const int outside = static_cast<int>(classes.size());
    classes.push_back({"outside_region", {255, 0, 255}, true, -1});
    std::vector<int> labels = map.labels();
    for (int i = 0; i < map.num_cells(); ++i)
      if (!keep[i]) labels[i] = outside;
    return FeatureMap::FromLabels(map.width(), map.height(), map.resolution(), map.origin(),
                                  std::move(classes), std::move(labels));
  }
  FeatureMap out = map;
  for (int i = 0; i < map.num_cells(); ++i)
    if (!keep[i]) out.set_obstacle(i, true);
  return out;
}

FeatureMap RemapClasses(const FeatureMap& map,
                        const std::vector<std::pair<std::string, std::string>>& rules) {
  if (!map.has_labels()) throw Error("--remap needs a label map (classes), not layers");
  std::vector<TerrainClass> classes = map.classes();
  std::vector<int> labels = map.labels();
  for (const auto& [from, to] : rules) {
    auto find = [&](const std::string& name) {
      for (std::size_t c = 0; c < classes.size(); ++c)
        if (classes[c].name == name) return static_cast<int>(c);
      return -1;
    };
    const int a = find(from);
    if (a < 0) throw Error("--remap " + from + "=" + to + ": no class '" + from + "'");
    if (to == "obstacle") {
      classes[a].obstacle = true;
      continue;
    }
    const int b = find(to);
    if (b < 0) throw Error("--remap " + from + "=" + to + ": no class '" + to + "'");
    if (a == b) continue;
    for (int& l : labels) {
      if (l == a) l = b;
      if (l > a) --l;  // class a leaves the list
    }
    classes.erase(classes.begin() + a);
  }
  FeatureMap out = FeatureMap::FromLabels(map.width(), map.height(), map.resolution(), map.origin(),
                                          std::move(classes), std::move(labels));
  if (out.num_free_cells() == 0) throw Error("--remap leaves no free cell");
  return out;
}

FeatureMap WithResolution(const FeatureMap& map, double resolution) {
  if (!(resolution > 0.0) || !std::isfinite(resolution))
    throw Error("--resolution must be a positive number of metres per cell");
  return SubMap(map, 0, 0, map.width(), map.height(), resolution, map.origin());
}

}  // namespace rabrl
