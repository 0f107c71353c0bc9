#include "rabrl/planner.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <string>

#include "rabrl/demonstration.h"
#include "rabrl/error.h"

namespace rabrl {

const double kSqrt2 = std::sqrt(2.0);
const Move kMoves[8] = {{1, 0, 1.0},    {-1, 0, 1.0},    {0, 1, 1.0},     {0, -1, 1.0},
                        {1, 1, kSqrt2}, {-1, 1, kSqrt2}, {1, -1, kSqrt2}, {-1, -1, kSqrt2}};

namespace {

struct Node {
  double f, g;
  int cell;
  // std::priority_queue pops the largest: "larger" = worse.
  bool operator<(const Node& o) const {
    if (f != o.f) return f > o.f;
    if (g != o.g) return g < o.g;
    return cell > o.cell;
  }
};

// A cell of the costmap for messages, world coordinates first.
std::string Name(const Costmap& cm, Cell c) {
  return CellName(cm.origin.x + (c.col + 0.5) * cm.resolution,
                  cm.origin.y + (cm.height - 1 - c.row + 0.5) * cm.resolution, c);
}

void CheckEndpoint(const Costmap& cm, Cell c, const char* what) {
  if (!cm.contains(c)) throw Error(std::string(what) + " " + Name(cm, c) + " is off the map");
  if (cm.is_lethal(cm.index(c)))
    throw Error(std::string(what) + " " + Name(cm, c) + " is in an obstacle");
}

}  // namespace

AStarPlanner::AStarPlanner(const Costmap& costmap)
    : cm_(costmap),
      min_cost_(costmap.finite_range().first),
      g_(costmap.cost.size()),
      parent_(costmap.cost.size()),
      stamp_(costmap.cost.size(), 0),
      closed_(costmap.cost.size(), 0) {}

PlanResult AStarPlanner::Plan(Cell start, Cell goal) {
  CheckEndpoint(cm_, start, "start");
  CheckEndpoint(cm_, goal, "goal");
  ++generation_;
  const double res = cm_.resolution;
  auto h = [&](int cell) {
    const double dx = std::abs(cell % cm_.width - goal.col);
    const double dy = std::abs(cell / cm_.width - goal.row);
    return (std::max(dx, dy) + (kSqrt2 - 1.0) * std::min(dx, dy)) * res * min_cost_;
  };
  std::priority_queue<Node> open;
  const int s = cm_.index(start), t = cm_.index(goal);
  g_[s] = 0.0;
  parent_[s] = -1;
  stamp_[s] = generation_;
  open.push({h(s), 0.0, s});
  PlanResult out;
  while (!open.empty()) {
    const Node n = open.top();
    open.pop();
    if (closed_[n.cell] == generation_) continue;
    closed_[n.cell] = generation_;
    ++out.expansions;
    if (n.cell == t) break;
    const int col = n.cell % cm_.width, row = n.cell / cm_.width;
    for (const Move& m : kMoves) {
      if (!MoveAllowed(cm_, col, row, m)) continue;
      const int nb = (row + m.drow) * cm_.width + col + m.dcol;
      if (closed_[nb] == generation_) continue;
      const double g = n.g + m.length * res * cm_.cost[nb];
      if (stamp_[nb] != generation_ || g < g_[nb]) {
        stamp_[nb] = generation_;
        g_[nb] = g;
        parent_[nb] = n.cell;
        open.push({g + h(nb), g, nb});
      }
    }
  }
  if (closed_[t] != generation_)
    throw Error("goal " + Name(cm_, goal) + " is unreachable from start " + Name(cm_, start));
  for (int c = t; c != -1; c = parent_[c]) out.cells.push_back(c);
  std::reverse(out.cells.begin(), out.cells.end());
  out.cost = g_[t];
  // Costs near the double's range add up to inf, and A* cannot rank such paths.
  if (!std::isfinite(out.cost))
    throw Error("the path's cost overflows a double: the costs are too large (lower the weights)");
  auto cell = [&](int i) { return Cell{i % cm_.width, i / cm_.width}; };
  for (std::size_t k = 1; k < out.cells.size(); ++k)
    out.length += StepLength(cell(out.cells[k - 1]), cell(out.cells[k]));
  out.length *= res;
  return out;
}

double PathCost(const Costmap& cm, const std::vector<int>& cells) {
  double c = 0.0;
  for (std::size_t k = 1; k < cells.size(); ++k) {
    const bool diagonal = cells[k] % cm.width != cells[k - 1] % cm.width &&
                          cells[k] / cm.width != cells[k - 1] / cm.width;
    c += (diagonal ? kSqrt2 : 1.0) * cm.cost[cells[k]];
  }
  return c;
}

PlanResult PlanPath(const Costmap& costmap, Cell start, Cell goal) {
  AStarPlanner planner(costmap);
  return planner.Plan(start, goal);
}

std::vector<double> CostToGo(const Costmap& cm, Cell goal) {
  CheckEndpoint(cm, goal, "goal");
  std::vector<double> d(cm.cost.size(), Costmap::kLethal);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  const int t = cm.index(goal);
  d[t] = 0.0;
  open.push({0.0, t});
  while (!open.empty()) {
    const auto [dist, cell] = open.top();
    open.pop();
    if (dist > d[cell]) continue;
    const int col = cell % cm.width, row = cell / cm.width;
    // A predecessor p reaches `cell` by the reverse move; moves are symmetric (the corner rule
    // looks at the same two cells both ways), so enumerate neighbours by the same table.
    for (const Move& m : kMoves) {
      if (!MoveAllowed(cm, col, row, m)) continue;
      const int p = (row + m.drow) * cm.width + col + m.dcol;
      const double nd = dist + m.length * cm.resolution * cm.cost[cell];
      if (nd < d[p]) {
        d[p] = nd;
        open.push({nd, p});
      }
    }
  }
  return d;
}

}  // namespace rabrl
