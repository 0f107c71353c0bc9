#pragma once
#include <functional>
#include <string>
#include <vector>

#include "rabrl/feature_map.h"
#include "rabrl/motion_graph.h"
#include "rabrl/random.h"
#include "rabrl/soft_value_iteration.h"

namespace rabrl::test {

// A label map from rows of characters: '.' asphalt, 'g' grass, 'm' mud, '#' building
// (obstacle). Features: grass, mud, asphalt (the paper's order). Resolution 1, origin 0.
FeatureMap CharMap(const std::vector<std::string>& rows, double resolution = 1.0);
// Rows for CharMap: n x n, 8 x 8 blocks of grass, mud or asphalt drawn from rng, then each
// cell an obstacle with probability `obstacles` (no draw when it is 0). Cheap asphalt pockets
// enclosed by costlier terrain are where soft value iteration converges slowest.
std::vector<std::string> BlockTerrain(int n, double obstacles, Rng& rng);
// The stopping rule's maps: CharMap of BlockTerrain(n, 0.2, rng) with the 3 x 3 cells at the
// centre made asphalt, so that the centre cell (n / 2, n / 2) is a free goal.
FeatureMap CentreGoalBlockMap(int n, Rng& rng);
// `count` positions > 0 of `order` at free cells of m drawn from rng (a cell the order does not
// hold, or its goal, is drawn again): the target cells of a solve.
std::vector<int> RandomPositions(const FeatureMap& m, const MotionGraph& g, const GoalOrder& order,
                                 Rng& rng, int count);
struct Edge {
  int to;
  double cost;
};
// The model's moves and costs l (kappa_w - r_w(s')), written out independently of MotionGraph.
std::vector<std::vector<Edge>> Moves(const FeatureMap& m, const std::vector<double>& w, double b);
// log Z(s, goal) of the robot model for every cell, from a dense solve of (I - M) z = e_goal with
// M[s, s'] = exp(-tau l (kappa_w - r_w(s'))) over the 8-connected moves (no corner cutting),
// written out independently of MotionGraph and the solver (-inf where the goal is unreachable).
// `keep` (one flag per cell, or empty for all): the cells the paths may use, the others obstacles.
std::vector<double> DenseLogZ(const FeatureMap& m, const std::vector<double>& w, double b, int goal,
                              double tau = 1.0, const std::vector<char>& keep = {});
// The message of the rabrl::Error that f throws, or "" when it throws none.
std::string ErrorOf(const std::function<void()>& f);
// A fresh empty temporary directory.
std::string TempDir(const std::string& name);
// Runs a shell command, returns its exit status; stdout+stderr into *output.
int Run(const std::string& command, std::string* output = nullptr);

}  // namespace rabrl::test
