#include "rabrl/motion_graph.h"

#include <algorithm>
#include <map>

#include "rabrl/error.h"
#include "rabrl/planner.h"

namespace rabrl {
namespace {
// The move m from free cell c exists: its target is free, and a diagonal's two orthogonal
// neighbours are too (no corner cutting).
bool MoveExists(const FeatureMap& map, Cell c, const Move& m) {
  if (!map.is_free(c.col + m.dcol, c.row + m.drow)) return false;
  return m.dcol == 0 || m.drow == 0 ||
         (map.is_free(c.col + m.dcol, c.row) && map.is_free(c.col, c.row + m.drow));
}
}  // namespace

MotionGraphSize MotionGraph::SizeOf(const FeatureMap& map) {
  MotionGraphSize s;
  for (int i = 0; i < map.num_cells(); ++i) {
    if (map.is_obstacle(i)) continue;
    ++s.nodes;
    for (const Move& m : kMoves) s.edges += MoveExists(map, map.cell(i), m);
  }
  return s;
}

MotionGraph MotionGraph::Build(const FeatureMap& map) {
  MotionGraph g;
  g.width = map.width();
  g.height = map.height();
  g.num_features = map.num_features();
  g.feature_names = map.feature_names();
  g.node_of_cell.assign(map.num_cells(), -1);
  for (int i = 0; i < map.num_cells(); ++i)
    if (!map.is_obstacle(i)) {
      g.node_of_cell[i] = g.num_nodes();
      g.cell_of_node.push_back(i);
    }
  g.offsets.reserve(g.num_nodes() + 1);
  g.targets.reserve(static_cast<std::size_t>(g.num_nodes()) * 8);
  g.diagonal.reserve(static_cast<std::size_t>(g.num_nodes()) * 8);
  g.offsets.push_back(0);
  for (int n = 0; n < g.num_nodes(); ++n) {
    const Cell c = map.cell(g.cell_of_node[n]);
    for (const Move& m : kMoves) {
      if (!MoveExists(map, c, m)) continue;
      g.targets.push_back(g.node_of_cell[map.index(c.col + m.dcol, c.row + m.drow)]);
      g.diagonal.push_back(m.dcol != 0 && m.drow != 0);
    }
    g.offsets.push_back(g.num_edges());
  }
  g.features.resize(static_cast<std::size_t>(g.num_nodes()) * g.num_features);
  for (int n = 0; n < g.num_nodes(); ++n)
    for (int k = 0; k < g.num_features; ++k)
      g.features[static_cast<std::size_t>(n) * g.num_features + k] =
          map.feature(k, g.cell_of_node[n]);
  // Terrain comes in runs of equal cells: a row equal to the previous node's is not looked up
  // (a lookup per node took ~30 ms at 512^2).
  std::map<std::vector<double>, int> rows;
  const auto row = [&](int n) {
    return g.features.begin() + static_cast<std::ptrdiff_t>(n) * g.num_features;
  };
  const auto changes = [&](int n) { return n == 0 || !std::equal(row(n), row(n + 1), row(n - 1)); };
  for (int n = 0; n < g.num_nodes(); ++n)
    if (changes(n)) rows.emplace(std::vector<double>(row(n), row(n + 1)), 0);
  int index = 0;
  for (auto& [r, i] : rows) {
    i = index++;
    g.distinct_rows.insert(g.distinct_rows.end(), r.begin(), r.end());
  }
  g.row_of_node.resize(g.num_nodes());
  for (int n = 0; n < g.num_nodes(); ++n)
    g.row_of_node[n] = changes(n) ? rows.find(std::vector<double>(row(n), row(n + 1)))->second
                                  : g.row_of_node[n - 1];
  return g;
}

std::vector<double> MotionGraph::Rewards(const std::vector<double>& w) const {
  if (static_cast<int>(w.size()) != num_features)
    throw Error("expected " + std::to_string(num_features) + " weights, got " +
                std::to_string(w.size()));
  std::vector<double> r(num_nodes(), 0.0);
  for (int n = 0; n < num_nodes(); ++n) {
    const double* phi = &features[static_cast<std::size_t>(n) * num_features];
    double s = 0.0;
    for (int k = 0; k < num_features; ++k) s += w[k] * phi[k];
    r[n] = s;
  }
  return r;
}

}  // namespace rabrl
