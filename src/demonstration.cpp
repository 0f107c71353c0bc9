#include "rabrl/demonstration.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "rabrl/error.h"

namespace rabrl {
namespace {

// Appends the step from the last cell of `out` to the 8-neighbour `next`, inserting an
// orthogonal detour when a diagonal would cut an obstacle corner.
bool AppendStep(const FeatureMap& map, std::vector<int>& out, Cell next) {
  const Cell cur = map.cell(out.back());
  const int dc = next.col - cur.col, dr = next.row - cur.row;
  if (!map.is_free(next.col, next.row)) return false;
  if (dc != 0 && dr != 0) {
    const bool a = map.is_free(cur.col + dc, cur.row);
    const bool b = map.is_free(cur.col, cur.row + dr);
    if (!a && !b) return false;
    if (!a || !b) {  // corner: go around through the free orthogonal neighbour
      out.push_back(a ? map.index(cur.col + dc, cur.row) : map.index(cur.col, cur.row + dr));
    }
  }
  out.push_back(map.index(next));
  return true;
}

}  // namespace

Demonstration MakeDemonstration(const FeatureMap& map, const std::vector<Pose>& poses,
                                std::string name) {
  Demonstration demo;
  demo.name = std::move(name);
  for (const Pose& p : poses) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y))
      throw Error(p.source + ": pose is not a finite number");
    const auto c = map.world_to_cell(p.x, p.y);
    if (!c)
      throw Error(p.source + ": pose (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                  ") is outside the map");
    if (map.is_obstacle(map.index(*c)))
      throw Error(p.source + ": pose (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                  ") is in an obstacle, cell " + CellName(map, *c));
    if (demo.cells.empty()) {
      demo.cells.push_back(map.index(*c));
      continue;
    }
    const Cell a = map.cell(demo.cells.back());
    if (a == *c) continue;
    // Line rasterization from a to c: at each step move one cell along the major axis, and along
    // the minor axis when the exact line has crossed the next cell boundary.
    const int dc = c->col - a.col, dr = c->row - a.row;
    const int n = std::max(std::abs(dc), std::abs(dr));
    Cell prev = a;
    for (int k = 1; k <= n; ++k) {
      const Cell q{a.col + static_cast<int>(std::lround(static_cast<double>(dc) * k / n)),
                   a.row + static_cast<int>(std::lround(static_cast<double>(dr) * k / n))};
      if (q == prev) continue;
      if (!AppendStep(map, demo.cells, q))
        throw Error(p.source +
                    ": the gap from the previous pose cannot be filled without "
                    "crossing an obstacle, at cell " +
                    CellName(map, q));
      prev = q;
    }
  }
  const std::string where = poses.empty() ? demo.name : poses.front().source;
  if (demo.cells.size() < 2)
    throw Error(where + ": demonstration '" + demo.name + "' has fewer than two distinct cells");
  if (demo.start() == demo.goal())
    throw Error(where + ": demonstration '" + demo.name + "' ends in the cell it starts in");
  return demo;
}

bool IsValidPath(const FeatureMap& map, const std::vector<int>& cells) {
  for (std::size_t k = 0; k < cells.size(); ++k) {
    if (cells[k] < 0 || cells[k] >= map.num_cells() || map.is_obstacle(cells[k])) return false;
    if (k == 0) continue;
    const Cell a = map.cell(cells[k - 1]), b = map.cell(cells[k]);
    const int dc = b.col - a.col, dr = b.row - a.row;
    if (std::abs(dc) > 1 || std::abs(dr) > 1 || (dc == 0 && dr == 0)) return false;
    if (dc != 0 && dr != 0 && (!map.is_free(a.col + dc, a.row) || !map.is_free(a.col, a.row + dr)))
      return false;
  }
  return true;
}

double PathLength(const FeatureMap& map, const std::vector<int>& cells) {
  double len = 0.0;
  for (std::size_t k = 1; k < cells.size(); ++k)
    len += StepLength(map.cell(cells[k - 1]), map.cell(cells[k]));
  return len * map.resolution();
}

std::vector<std::vector<int>> DemonstrationsByGoal(const std::vector<Demonstration>& demos) {
  std::vector<std::vector<int>> groups;
  for (std::size_t j = 0; j < demos.size(); ++j) {
    auto it = std::find_if(groups.begin(), groups.end(), [&](const std::vector<int>& g) {
      return demos[g[0]].goal() == demos[j].goal();
    });
    if (it == groups.end()) it = groups.insert(groups.end(), std::vector<int>{});
    it->push_back(static_cast<int>(j));
  }
  return groups;
}

}  // namespace rabrl
