#pragma once
// The benchmarks' random terrain (docs/benchmarks.md): 8 x 8-cell blocks of grass, mud and
// asphalt, a share of single-cell obstacles, seeded; cell 0 asphalt. And their demonstrations.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "rabrl/feature_map.h"
#include "rabrl/random.h"
#include "rabrl/robot_model.h"

namespace rabrl::bench {

inline FeatureMap RandomTerrain(int n, std::uint64_t seed, double obstacles = 0.2) {
  Rng rng(seed);
  std::vector<TerrainClass> classes = {{"grass", {0, 128, 0}, false, -1},
                                       {"mud", {139, 69, 19}, false, -1},
                                       {"asphalt", {128, 128, 128}, false, -1},
                                       {"building", {0, 0, 0}, true, -1}};
  std::vector<int> labels(static_cast<std::size_t>(n) * n);
  const int bs = 8;
  std::vector<int> block((n / bs + 1) * (n / bs + 1));
  for (auto& b : block) b = static_cast<int>(rng.below(3));
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      labels[r * n + c] = rng.uniform() < obstacles ? 3 : block[(r / bs) * (n / bs + 1) + c / bs];
  labels[0] = 2;
  return FeatureMap::FromLabels(n, n, 0.5, {}, classes, labels);
}

// 5 paths sampled from w = (-1, -2, 0.5) between seeded random free cells of a square map.
inline std::vector<Demonstration> FiveDemos(const FeatureMap& map, const RobotModel& model) {
  std::vector<Demonstration> demos;
  Rng rng(9);
  const int n = map.width();
  auto free_cell = [&] {
    int c;
    do c = map.index(static_cast<int>(rng.below(n)), static_cast<int>(rng.below(n)));
    while (map.is_obstacle(c));
    return c;
  };
  for (int k = 0; k < 5; ++k) {
    const int goal = free_cell();
    const SoftValues sv = model.Solve({-1.0, -2.0, 0.5}, goal);
    int start;
    do start = free_cell();
    while (start == goal || !std::isfinite(sv.ValueAtNode(model.graph().node_of_cell[start])));
    Demonstration d;
    d.name = std::string("d").append(std::to_string(k));
    d.cells = model.SamplePath(sv, start, rng);
    demos.push_back(d);
  }
  return demos;
}

}  // namespace rabrl::bench
