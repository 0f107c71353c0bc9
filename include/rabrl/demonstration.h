#pragma once
// A demonstration (paper Sec. III-B): a path a person drove, as an 8-connected cell path from its
// start (first cell) to its goal (last cell).
#include <string>
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl {

// One recorded pose in world metres; `source` names where it came from ("demos.csv:12") so that
// errors can point at it.
struct Pose {
  double x = 0.0;
  double y = 0.0;
  std::string source;
};

struct Demonstration {
  std::string name;
  std::vector<int> cells;  // linear cell indices, consecutive cells 8-neighbours
  int start() const { return cells.front(); }
  int goal() const { return cells.back(); }
};

// Turns poses into a cell path: consecutive poses in one cell merge; a gap between two poses is
// filled by a line rasterization whose diagonal steps never cut an obstacle corner (a diagonal is
// replaced by two orthogonal steps through a free cell). Throws Error naming the pose's source
// for: a non-finite pose, a pose off the map or in an obstacle, a gap that cannot be filled
// without crossing an obstacle, fewer than two distinct cells, or start == goal.
Demonstration MakeDemonstration(const FeatureMap& map, const std::vector<Pose>& poses,
                                std::string name);

// True when consecutive cells are distinct 8-neighbours, every cell is free and no diagonal step
// cuts a corner: the moves the robot model and the planner allow.
bool IsValidPath(const FeatureMap& map, const std::vector<int>& cells);

// Length of the move between two 8-neighbour cells, in cells: 1 or sqrt 2.
inline double StepLength(Cell a, Cell b) {
  return (a.col != b.col && a.row != b.row) ? 1.4142135623730951 : 1.0;
}

// The demonstrations' indices grouped by goal: the groups in the order of their goals' first
// appearance, each group in the demonstrations' order. Drives toward one goal share its solve and
// their flows (RobotModel::ExpectedVisits from several starts).
std::vector<std::vector<int>> DemonstrationsByGoal(const std::vector<Demonstration>& demos);

// Path length in metres (1 or sqrt 2 cells per step, times resolution).
double PathLength(const FeatureMap& map, const std::vector<int>& cells);

}  // namespace rabrl
