#pragma once
// Grid planning on a Costmap: 8-connected, a diagonal move only when both orthogonal neighbours
// are free (no corner cutting), move cost = step length (1 or sqrt 2 cells, times resolution)
// x cost of the entered cell.
#include <vector>

#include "rabrl/costmap.h"

namespace rabrl {

struct PlanResult {
  std::vector<int> cells;  // start ... goal
  double cost = 0.0;       // sum of move costs
  double length = 0.0;     // metres
  long expansions = 0;     // nodes closed by the search
};

// A* with the octile heuristic scaled by the smallest finite cell cost (admissible and
// consistent). Ties on f are broken by larger g, then by smaller cell index, so the same inputs
// always give the same path. Reuses its buffers across queries (one planner per thread).
class AStarPlanner {
 public:
  explicit AStarPlanner(const Costmap& costmap);
  // Throws Error when start or goal is off the map or lethal, or the goal is unreachable.
  PlanResult Plan(Cell start, Cell goal);

 private:
  const Costmap& cm_;
  double min_cost_;
  std::vector<double> g_;
  std::vector<int> parent_;
  std::vector<unsigned> stamp_;  // g_/parent_ valid when stamp_ == generation_
  std::vector<unsigned> closed_;
  unsigned generation_ = 0;
};

// One-shot convenience.
PlanResult PlanPath(const Costmap& costmap, Cell start, Cell goal);

// The robot model's path cost C(xi) = sum over moves of the move's length in cells (1 or sqrt 2)
// x the entered cell's cost: costmap units, nats for a demonstrator at tau = 1 (docs/model.md).
// PlanResult::cost is the same sum with lengths in metres, i.e. resolution x C(xi).
double PathCost(const Costmap& costmap, const std::vector<int>& cells);

// Dijkstra from `goal` over reversed moves: cost-to-go of every cell (+inf when the goal cannot
// be reached or the cell is lethal). The move cost into s' is charged as in Plan.
std::vector<double> CostToGo(const Costmap& costmap, Cell goal);

// The 8 moves in a fixed order: E, W, S, N, then the diagonals.
struct Move {
  int dcol, drow;
  double length;  // in cells
};
extern const Move kMoves[8];

// Whether the move from (col,row) by m stays on the map, enters a non-lethal cell and, if
// diagonal, has both orthogonal neighbours non-lethal.
inline bool MoveAllowed(const Costmap& cm, int col, int row, const Move& m) {
  const int c = col + m.dcol, r = row + m.drow;
  if (c < 0 || r < 0 || c >= cm.width || r >= cm.height) return false;
  if (cm.cost[r * cm.width + c] == Costmap::kLethal) return false;
  if (m.dcol != 0 && m.drow != 0)
    return cm.cost[row * cm.width + c] != Costmap::kLethal &&
           cm.cost[r * cm.width + col] != Costmap::kLethal;
  return true;
}

}  // namespace rabrl
