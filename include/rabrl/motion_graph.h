#pragma once
// The robot model's state graph (docs/model.md): states are the free cells of a FeatureMap,
// actions the 8 moves, a diagonal only when both orthogonal neighbours are free. Stored as CSR
// over "nodes" (free cells, in map index order).
#include <cstdint>
#include <string>
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl {

struct MotionGraphSize {
  long nodes = 0, edges = 0;
};

struct MotionGraph {
  int width = 0, height = 0, num_features = 0;
  std::vector<std::string> feature_names;
  std::vector<int> cell_of_node;       // node -> map cell index
  std::vector<int> node_of_cell;       // map cell -> node, or -1 for obstacles
  std::vector<int> offsets;            // node -> first edge; size num_nodes() + 1
  std::vector<int> targets;            // edge -> target node
  std::vector<std::uint8_t> diagonal;  // edge -> 1 for a diagonal (length sqrt 2)
  std::vector<double> features;        // node-major phi: features[node * D + k]
  std::vector<double> distinct_rows;   // the distinct phi(s) of the nodes, row-major (D each)
  std::vector<int> row_of_node;        // node -> its phi's index in distinct_rows

  int num_nodes() const { return static_cast<int>(cell_of_node.size()); }
  int num_edges() const { return static_cast<int>(targets.size()); }

  static MotionGraph Build(const FeatureMap& map);
  // num_nodes() and num_edges() of Build(map), counted without building it.
  static MotionGraphSize SizeOf(const FeatureMap& map);
  // r(s) = w . phi(s) for every node.
  std::vector<double> Rewards(const std::vector<double>& weights) const;
};

}  // namespace rabrl
