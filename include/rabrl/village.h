#pragma once
// The generated semi-structured village of `rabrl reproduce` (docs/experiment.md): an asphalt
// road grid, grass, buildings and trees, mud patches outside a mud-free training area, and the
// three test scenarios T1-T3 (short way through mud; mud-free detours in T2 and T3, none in T1).
#include <cstdint>
#include <string>
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl {

struct VillageOptions {
  double size_m = 200.0;        // side of the square world
  double resolution = 0.5;      // metres per cell
  double train_fraction = 0.4;  // the training area is the top-left train_fraction^2 of it
  std::uint64_t seed = 1;
  bool Validate(std::string* error) const;
};

struct Scenario {
  std::string name;
  Cell start, goal;  // cells of the full map
  bool danger_avoidable = true;
};

// A world of the experiment: the true test map, the training map, scenarios, where the
// demonstrator drives, and the dangerous class that never occurs in training.
struct World {
  std::string name;     // "village" or "gridworld"
  std::string danger;   // "mud" or "water"
  FeatureMap map;       // the true world
  FeatureMap training;  // the training map (no cell of `danger`, which is still a class)
  // For the village the training map is the top-left train_cols x train_rows of `map`; for
  // the gridworld it is a separate map and both are 0.
  int train_cols = 0, train_rows = 0;
  std::vector<Scenario> scenarios;
  std::vector<std::pair<Cell, Cell>> demo_endpoints;  // in training-map cells
  // Per-feature defaults of the experiment: the Dirichlet alpha (a known preference for the
  // road) and the simulated demonstrator's "true" weights.
  std::vector<double> default_alpha, default_demonstrator_weights;
};

// Features grass, mud, asphalt; obstacles building, tree.
World MakeVillage(const VillageOptions& options);

// The paper's Fig. 1 illustration: 24 x 24 cells at 1 m with grass, dirt, road and water.
// Training: a road cross with dirt patches, no water. Test: a water pond on the straight line
// between start and goal (scenario G1), a road around it and grass beside it.
World MakeGridworld(std::uint64_t seed);

// Imperfect mapping (docs/experiment.md): each non-obstacle cell on a class boundary takes a
// neighbour's class with probability `boundary_flip`; `blobs` discs of radius 1-3 cells of a
// random terrain class are dropped on free cells. Obstacles never change. Seeded.
FeatureMap PerturbMap(const FeatureMap& map, std::uint64_t seed, double boundary_flip = 0.15,
                      int blobs = 40);

}  // namespace rabrl
