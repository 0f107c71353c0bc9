#pragma once
// A semantic terrain grid (paper Sec. III-A): every cell has terrain features phi(s) in [0,1] or
// is an obstacle. Geometry follows ROS map_server: `origin` is the world pose of the lower-left
// corner of the lower-left cell, yaw 0; image row 0 is the top row.
//
// Cells are addressed by (col, row) with row 0 the TOP row (image order, MovingAI order), and by
// the linear index row * width + col. World coordinates of a cell centre:
//   x = origin.x + (col + 0.5) * resolution
//   y = origin.y + (height - 1 - row + 0.5) * resolution
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rabrl {

struct Origin {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

struct Cell {
  int col = 0;
  int row = 0;
  bool operator==(const Cell&) const = default;
};

using Rgb = std::array<std::uint8_t, 3>;

// A class of a label map (or a feature of a layered map). Obstacle classes are not features.
struct TerrainClass {
  std::string name;
  Rgb color{0, 0, 0};
  bool obstacle = false;
  int feature = -1;  // index into the feature layers, -1 for obstacle classes
};

class FeatureMap {
 public:
  FeatureMap() = default;
  // A map whose features are `feature_names`, every cell free with all features 0.
  FeatureMap(int width, int height, double resolution, Origin origin,
             std::vector<std::string> feature_names);

  // Builds a label map: `classes` (features and obstacle classes) and one class id per cell.
  static FeatureMap FromLabels(int width, int height, double resolution, Origin origin,
                               std::vector<TerrainClass> classes, std::vector<int> labels);

  int width() const { return width_; }
  int height() const { return height_; }
  int num_cells() const { return width_ * height_; }
  double resolution() const { return resolution_; }
  const Origin& origin() const { return origin_; }
  int num_features() const { return static_cast<int>(feature_names_.size()); }
  const std::vector<std::string>& feature_names() const { return feature_names_; }
  // Index of a feature by name, or -1.
  int feature_index(std::string_view name) const;

  int index(int col, int row) const { return row * width_ + col; }
  int index(Cell c) const { return index(c.col, c.row); }
  Cell cell(int index) const { return {index % width_, index / width_}; }
  bool contains(int col, int row) const {
    return col >= 0 && row >= 0 && col < width_ && row < height_;
  }

  // map_server conventions (see the file comment).
  std::optional<Cell> world_to_cell(double x, double y) const;
  std::array<double, 2> cell_to_world(Cell c) const;

  float feature(int f, int cell) const { return layers_[f][cell]; }
  void set_feature(int f, int cell, float value) { layers_[f][cell] = value; }
  const std::vector<float>& layer(int f) const { return layers_[f]; }
  bool is_obstacle(int cell) const { return obstacle_[cell] != 0; }
  bool is_free(int col, int row) const {
    return contains(col, row) && !is_obstacle(index(col, row));
  }
  void set_obstacle(int cell, bool obstacle) { obstacle_[cell] = obstacle ? 1 : 0; }
  // Per cell (linear index): 1 for an obstacle (the Python package's zero-copy views).
  const std::vector<std::uint8_t>& obstacle_mask() const { return obstacle_; }
  int num_free_cells() const;

  // Label maps: one class per cell. For a layered map has_labels() is false.
  bool has_labels() const { return !labels_.empty(); }
  const std::vector<TerrainClass>& classes() const { return classes_; }
  int label(int cell) const { return labels_.empty() ? -1 : labels_[cell]; }
  const std::vector<int>& labels() const { return labels_; }  // empty for a layered map
  // Changes a cell's class and keeps features and obstacle mask consistent.
  void set_label(int cell, int class_id);
  int class_index(std::string_view name) const;
  // Cells per class (label maps), or per feature with value > 0.5 plus an "obstacle" entry.
  std::vector<std::pair<std::string, long>> class_cell_counts() const;

 private:
  int width_ = 0;
  int height_ = 0;
  double resolution_ = 1.0;
  Origin origin_;
  std::vector<std::string> feature_names_;
  std::vector<std::vector<float>> layers_;
  std::vector<std::uint8_t> obstacle_;
  std::vector<TerrainClass> classes_;
  std::vector<int> labels_;
};

// The map with only the named features, in that order (a map of feature layers; obstacles kept):
// `rabrl learn --features`. Throws Error naming a feature the map does not have.
FeatureMap SelectFeatures(const FeatureMap& map, const std::vector<std::string>& names);

// A cell for messages, in the inputs' world coordinates first: "(x 1.25, y 7.75 m; col 2, row 14
// from the top)".
std::string CellName(double x, double y, Cell c);
std::string CellName(const FeatureMap& map, Cell c);

}  // namespace rabrl
