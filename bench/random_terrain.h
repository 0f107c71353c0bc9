#pragma once
// The benchmarks' random terrain (docs/benchmarks.md): 8 x 8-cell blocks of grass, mud and
// asphalt, a share of single-cell obstacles, seeded; cell 0 asphalt.
#include <cstdint>
#include <vector>

#include "rabrl/feature_map.h"
#include "rabrl/random.h"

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

}  // namespace rabrl::bench
