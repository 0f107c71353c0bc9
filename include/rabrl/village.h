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
  double size_m = 200.0;      // side of the square world
  double resolution = 0.5;    // metres per cell
  double train_fraction = 0.4;  // the training area is the top-left train_fraction^2 of it
  std::uint64_t seed = 1;
  bool Validate(std::string* error) const;
};

struct Scenario {
  std::string name;
  Cell start, goal;  // cells of the full map
  bool mud_avoidable = true;
};

struct Village {
  FeatureMap map;       // the true world; features grass, mud, asphalt
  FeatureMap training;  // the training area (no mud; "mud" still a declared class)
  int train_cols = 0, train_rows = 0;  // its size; it is the top-left corner of `map`
  std::vector<Scenario> scenarios;
  std::vector<std::pair<Cell, Cell>> demo_endpoints;  // in training-map cells
};

Village MakeVillage(const VillageOptions& options);

// Imperfect mapping (docs/experiment.md): each non-obstacle cell on a class boundary takes a
// neighbour's class with probability `boundary_flip`; `blobs` discs of radius 1-3 cells of a
// random terrain class are dropped on free cells. Obstacles never change. Seeded.
FeatureMap PerturbMap(const FeatureMap& map, std::uint64_t seed, double boundary_flip = 0.15,
                      int blobs = 40);

}  // namespace rabrl
