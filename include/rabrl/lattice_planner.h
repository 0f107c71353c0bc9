#pragma once
// A kinematic state-lattice planner (the paper drove its costmaps with SBPL's): states (cell,
// heading) on the costmap's grid, edges the motion primitives of a MotionPrimitiveSet, A* with an
// admissible and consistent heuristic, so the path found is a cheapest lattice path
// (docs/planning.md).
//
// Edge cost of a primitive driven from a cell (the model's own cost of driving that curve):
//   c(e) = m * sum over the cells s the primitive's polyline crosses of len(s) * cost(s),
// len(s) the polyline's length inside s in cells (exact, by grid traversal), cost(s) the
// costmap's cost per cell length, and m the product of the penalties that apply (turn, reverse,
// change of turn direction, SBPL's cost multiplier), each >= 1. A path's cost C(xi) is the sum
// over its primitives, in the same units as the grid planner's PathCost. A primitive may not
// touch a lethal cell (a cell it only touches at a corner included) or leave the map.
#include <cmath>
#include <limits>
#include <vector>

#include "rabrl/costmap.h"
#include "rabrl/motion_primitives.h"

namespace rabrl {

struct LatticePlannerOptions {
  double turn_penalty = 1.0;     // multiplies a turning primitive's cost (>= 1; 1 = off)
  double reverse_penalty = 1.0;  // multiplies a primitive driven backwards (>= 1)
  // Multiplies a turn opposite to the last turn (straights in between do not reset it); >= 1.
  // Other than 1 it adds the last turn direction to the state (3x the states).
  double change_penalty = 1.0;
  double robot_radius = 0.0;  // metres: cells within it of an obstacle cell's centre are lethal
  // Also drive every primitive backwards (the set's allow_reverse turns this on as well).
  bool allow_reverse = false;
  double goal_tolerance = 0.0;  // metres: a cell whose centre is this close to the goal's is a goal
  // Radians: headings this close to the goal's yaw are goals (the nearest heading always is).
  double yaw_tolerance = 0.0;
  // Weighted A* (>= 1): the heuristic times this. 1 finds a cheapest path; w > 1 finds a path
  // of cost at most w times the cheapest, usually with far fewer expansions (docs/planning.md).
  double heuristic_weight = 1.0;
};
// Throws Error naming the option for a penalty < 1, or a negative or non-finite radius or
// tolerance.
void ValidateLatticePlannerOptions(const LatticePlannerOptions& options);

// A pose in world metres; yaw in radians, NaN for "any heading" (start or goal).
struct LatticePose {
  double x = 0.0, y = 0.0;
  double yaw = std::numeric_limits<double>::quiet_NaN();
};

struct LatticeStep {
  int primitive = 0;     // MotionPrimitive::id
  bool reverse = false;  // driven backwards
};

struct LatticePlanResult {
  std::vector<LatticePose> poses;  // start, then every primitive's poses, in world metres
  std::vector<LatticeStep> steps;
  std::vector<int> cells;  // the cells the path crosses, in order, consecutive ones distinct
  double cost = 0.0;       // C(xi): sum of edge costs (cell lengths x cost x penalties)
  double length = 0.0;     // metres along the primitives (their trajectory_length)
  long expansions = 0;     // states closed by the search
};

// Obstacle inflation for a circular robot: every cell whose centre is within `radius` metres of
// an obstacle cell's centre becomes lethal. Throws Error when no free cell is left.
Costmap InflateObstacles(const Costmap& costmap, double radius);

class LatticePlanner {
 public:
  // Throws Error when the primitives' grid resolution differs from the costmap's (1e-6
  // relative), the options are invalid, reverse is asked of a heading set without opposite
  // headings, or the state space exceeds 2^31 states.
  LatticePlanner(const Costmap& costmap, const MotionPrimitiveSet& primitives,
                 LatticePlannerOptions options = {});
  // A cheapest lattice path from the start's cell (its nearest heading, or every heading when
  // its yaw is NaN) to a goal state. Throws Error when an end is off the map or lethal, or no
  // goal state is reachable.
  LatticePlanResult Plan(const LatticePose& start, const LatticePose& goal);

  // ---- the lattice as a graph (for tests and tools) ----
  // state = (slot(cell) * headings + heading) * turns + last_turn, last_turn 0 (none), 1 (left)
  // or 2 (right), turns = 3 when change_penalty != 1, else 1. Cells are stored in tiles of
  // kTile x kTile (tiles row-major, cells row-major inside; slot = tile * kTile^2 + place), so
  // that a motion's end state is usually a few kilobytes from its start: with row-major cells
  // each successor of a 1024^2 search was a cache miss. num_states counts the tiles' padding.
  struct Edge {
    int to;
    int cell;  // cell_of(to)
    double cost;
    int motion;  // index into the compiled motions (a primitive, forwards or backwards)
    // (cell * headings + heading) * turns + last turn: the search's last tie-break, the state
    // numbering of row-major cells (the order of the paths returned does not depend on tiles)
    unsigned rank;
  };
  int num_states() const { return num_states_; }
  int turns() const { return turns_; }
  int num_headings() const { return headings_; }
  int state(int cell, int heading, int last_turn = 0) const {
    return (SlotOf(cell) * headings_ + heading) * turns_ + last_turn;
  }
  int cell_of(int state) const { return CellOfSlot(state / (headings_ * turns_)); }
  int heading_of(int state) const { return state / turns_ % headings_; }
  // The heading index nearest a yaw.
  int NearestHeading(double yaw) const;
  void Successors(int state, std::vector<Edge>* out) const;
  // The factor alpha <= 1 of the 2-D heuristic (docs/planning.md): every primitive's cost is at
  // least alpha times a walk's cost on the 8-connected cell graph.
  double grid_heuristic_factor() const { return alpha_; }
  // Which obstacle-free curve bound the heuristic takes for an exact goal pose: Dubins for an
  // ackermann set driven forwards, Reeds-Shepp with reverse, none for other motion models.
  bool uses_dubins_heuristic() const { return curve_bound_ == CurveBound::kDubins; }
  bool uses_reeds_shepp_heuristic() const { return curve_bound_ == CurveBound::kReedsShepp; }
  // The per-cell part of the heuristic: for a cheapest-path search (heuristic_weight 1) with a
  // set of at most kHeadingFreeShapes motions of distinct shape, the heading-free graph's
  // distance (every motion from every cell, headings dropped: docs/planning.md); else alpha
  // times the 2-D graph's (cheaper to compute, and a weighted search expands few states). Either
  // is a lower bound of every state's cost to the goal cells and consistent along every lattice
  // edge. The heading-free one is computed toward start_cell (exact in an ellipse about the
  // start and goal, a lower bound elsewhere); +inf where no goal cell can be reached, 0 where
  // the start cannot reach (no search goes there).
  static constexpr int kHeadingFreeShapes = 256;
  bool uses_heading_free_bound() const {
    return options_.heuristic_weight == 1.0 &&
           static_cast<int>(shapes_.size()) <= kHeadingFreeShapes;
  }
  std::vector<double> CellCostToGoBound(int start_cell, const std::vector<int>& goal_cells) const;
  const Costmap& costmap() const { return cm_; }  // inflated by robot_radius

  struct SweptCell {
    int dcol, drow;
    double length;  // in cells; 0 for a cell touched at a corner
  };
  struct Motion {
    int primitive = 0;
    bool reverse = false;
    int start_heading = 0, end_heading = 0;
    int dcol = 0, drow = 0;
    int turn = 0;             // 0 straight, 1 left (heading increases), 2 right
    double multiplier = 1.0;  // turn and reverse penalties x the file's cost multiplier
    double length = 0.0;      // metres (trajectory_length)
    double polyline = 0.0;    // cells
    std::vector<SweptCell> swept;
    int min_dcol = 0, max_dcol = 0, min_drow = 0, max_drow = 0;
    std::vector<PrimitivePose> poses;  // metres from the start cell's centre, yaw included
  };
  const std::vector<Motion>& motions() const { return motions_; }

 private:
  static constexpr int kTile = 8;
  int SlotOf(int cell) const { return SlotOf(cell % cm_.width, cell / cm_.width); }
  int SlotOf(int col, int row) const {
    return ((row / kTile) * tiles_x_ + col / kTile) * (kTile * kTile) + (row % kTile) * kTile +
           col % kTile;
  }
  int CellOfSlot(int slot) const {
    const int tile = slot / (kTile * kTile), place = slot % (kTile * kTile);
    return ((tile / tiles_x_) * kTile + place / kTile) * cm_.width + (tile % tiles_x_) * kTile +
           place % kTile;
  }
  void CompileMotions(const MotionPrimitiveSet& set);
  bool EdgeCost(int col, int row, const Motion& m, double* cost) const;
  std::vector<double> GridHeuristic(const std::vector<int>& goal_cells) const;
  std::vector<double> HeadingFreeBound(int start_cell, const std::vector<int>& goal_cells) const;

  Costmap cm_;
  MotionPrimitiveSet set_;
  LatticePlannerOptions options_;
  int headings_ = 0, turns_ = 1, num_states_ = 0, tiles_x_ = 1;
  std::vector<Motion> motions_;
  std::vector<std::vector<int>> by_heading_;  // motions starting at each heading
  std::vector<int> shapes_;  // motions of distinct shape: the heading-free bound's edges
  double alpha_ = 1.0, min_cost_ = 0.0, polyline_ratio_ = 1.0;
  enum class CurveBound { kNone, kDubins, kReedsShepp };
  CurveBound curve_bound_ = CurveBound::kNone;
  // Search buffers, zero-filled by calloc per query: the pages a search never touches are never
  // mapped, so a query costs what it visits, not the whole (cell x heading) space.
  struct Buffers;
};

}  // namespace rabrl
