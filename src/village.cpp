#include "rabrl/village.h"

#include <algorithm>
#include <cmath>

#include "rabrl/error.h"
#include "rabrl/random.h"

namespace rabrl {
namespace {
enum Class { kGrass = 0, kMud = 1, kAsphalt = 2, kBuilding = 3, kTree = 4 };

std::vector<TerrainClass> VillageClasses() {
  // Colours of the paper's Fig. 3: grass green, mud brown, asphalt grey.
  return {{"grass", {0, 128, 0}, false, -1},
          {"mud", {139, 69, 19}, false, -1},
          {"asphalt", {128, 128, 128}, false, -1},
          {"building", {40, 40, 40}, true, -1},
          {"tree", {0, 70, 20}, true, -1}};
}
}  // namespace

bool VillageOptions::Validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(resolution > 0)) return fail("resolution must be > 0");
  if (!(size_m / resolution >= 120)) return fail("the world must be at least 120 cells wide");
  if (!(size_m / resolution <= 4000)) return fail("the world must be at most 4000 cells wide");
  if (!(train_fraction >= 0.25 && train_fraction <= 0.45))
    return fail("train_fraction must be in [0.25, 0.45]");
  return true;
}

World MakeVillage(const VillageOptions& o) {
  std::string err;
  if (!o.Validate(&err)) throw Error("village: " + err);
  Rng rng(o.seed);
  const int n = static_cast<int>(std::lround(o.size_m / o.resolution));
  auto S = [&](double f) { return static_cast<int>(std::lround(f * n)); };  // fraction -> cells
  std::vector<int> lab(static_cast<std::size_t>(n) * n, kGrass);
  auto at = [&](int c, int r) -> int& { return lab[static_cast<std::size_t>(r) * n + c]; };
  auto inside = [&](int c, int r) { return c >= 0 && r >= 0 && c < n && r < n; };
  auto disc = [&](double cc, double cr, double rad, int cls, bool keep_roads) {
    for (int r = static_cast<int>(cr - rad) - 1; r <= cr + rad + 1; ++r)
      for (int c = static_cast<int>(cc - rad) - 1; c <= cc + rad + 1; ++c)
        if (inside(c, r) && std::hypot(c - cc, r - cr) <= rad &&
            !(keep_roads && at(c, r) == kAsphalt))
          at(c, r) = cls;
  };
  // Road grid: three roads each way, about 5 m wide, positions jittered by the seed.
  const int half = std::max(2, static_cast<int>(std::lround(2.5 / o.resolution)));
  std::vector<int> rows, cols;
  for (double f : {0.2, 0.5, 0.8}) {
    rows.push_back(S(f + rng.uniform(-0.02, 0.02)));
    cols.push_back(S(f + rng.uniform(-0.02, 0.02)));
  }
  for (int r0 : rows)
    for (int r = r0 - half; r <= r0 + half; ++r)
      for (int c = 0; c < n; ++c) at(c, r) = kAsphalt;
  for (int c0 : cols)
    for (int c = c0 - half; c <= c0 + half; ++c)
      for (int r = 0; r < n; ++r) at(c, r) = kAsphalt;
  // Buildings: a few rectangles per block, kept off the roads with a grass margin.
  std::vector<int> edges_r = {0, rows[0], rows[1], rows[2], n},
                   edges_c = {0, cols[0], cols[1], cols[2], n};
  const int margin = half + S(0.03);
  for (int bi = 0; bi + 1 < 5; ++bi)
    for (int bj = 0; bj + 1 < 5; ++bj) {
      const int r0 = edges_r[bi] + margin, r1 = edges_r[bi + 1] - margin;
      const int c0 = edges_c[bj] + margin, c1 = edges_c[bj + 1] - margin;
      if (r1 - r0 < S(0.06) || c1 - c0 < S(0.06)) continue;
      for (int k = 0; k < 2; ++k) {
        const int h = S(rng.uniform(0.03, 0.06)), w = S(rng.uniform(0.03, 0.06));
        const int rr = r0 + static_cast<int>(rng.below(std::max(1, r1 - r0 - h)));
        const int cc = c0 + static_cast<int>(rng.below(std::max(1, c1 - c0 - w)));
        for (int r = rr; r < rr + h && r < r1; ++r)
          for (int c = cc; c < cc + w && c < c1; ++c) at(c, r) = kBuilding;
      }
    }
  // Trees on grass.
  for (int k = 0; k < n * n / 900; ++k) {
    const int c = static_cast<int>(rng.below(n)), r = static_cast<int>(rng.below(n));
    if (at(c, r) == kGrass) at(c, r) = kTree;
  }
  const int tn = S(o.train_fraction);
  // Mud, only outside the training area, around the scenarios.
  World v;
  const double m = 1.0 / o.resolution;  // cells per metre
  // T2: a mud patch across the vertical road cols[2] between rows[1] and rows[2]: the road goes
  // through it; grass around it is a mud-free detour.
  {
    const double cc = cols[2], cr = (rows[1] + rows[2]) / 2.0;
    disc(cc, cr, 9 * m, kMud, false);
    v.scenarios.push_back({"T2", {cols[2], rows[1]}, {cols[2], rows[2]}, true});
  }
  // T3: a grass field with a mud pond on the diagonal between two road corners; the roads
  // around the block are mud-free.
  {
    const int r0 = rows[1] + half + 1, r1 = rows[2] - half - 1, c0 = cols[1] + half + 1,
              c1 = cols[2] - half - 1;
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c)
        if (at(c, r) != kAsphalt) at(c, r) = kGrass;  // clear the block
    disc((c0 + c1) / 2.0, (r0 + r1) / 2.0, std::min(r1 - r0, c1 - c0) * 0.3, kMud, true);
    v.scenarios.push_back({"T3", {c0 + 2, r0 + 2}, {c1 - 2, r1 - 2}, true});
  }
  // T1: the goal stands in a mud field that reaches the road: mud cannot be avoided, only
  // minimised. The field is long along the road, so a mud-tolerant model drives in it.
  {
    const int r0 = rows[2] + half + 1, c0 = cols[0] + S(0.05), c1 = cols[1] - S(0.05);
    const int depth = static_cast<int>(12 * m);
    for (int r = r0; r < std::min(n, r0 + depth); ++r)
      for (int c = c0; c <= c1; ++c) at(c, r) = kMud;
    const Cell goal{(c0 + c1) / 2, std::min(n - 1, r0 + depth / 2)};
    v.scenarios.push_back({"T1", {cols[0], rows[2]}, goal, false});
  }
  v.name = "village";
  v.danger = "mud";
  v.default_alpha = {2.0, 1.2, 4.0};  // grass, mud, asphalt
  v.default_demonstrator_weights = {-1.0, -2.0, 1.0};
  std::sort(v.scenarios.begin(), v.scenarios.end(),
            [](const Scenario& a, const Scenario& b) { return a.name < b.name; });
  for (auto& s : v.scenarios)
    for (Cell c : {s.start, s.goal})
      at(c.col, c.row) =
          at(c.col, c.row) == kMud ? kMud : (at(c.col, c.row) == kAsphalt ? kAsphalt : kGrass);
  v.map = FeatureMap::FromLabels(n, n, o.resolution, {0.0, 0.0, 0.0}, VillageClasses(), lab);
  // The training area: the top-left corner, which no mud reaches.
  std::vector<int> tl(static_cast<std::size_t>(tn) * tn);
  for (int r = 0; r < tn; ++r)
    for (int c = 0; c < tn; ++c) {
      tl[static_cast<std::size_t>(r) * tn + c] = at(c, r);
      if (at(c, r) == kMud) throw Error("village: mud inside the training area");
    }
  v.train_cols = v.train_rows = tn;
  v.training = FeatureMap::FromLabels(tn, tn, o.resolution, {0.0, (n - tn) * o.resolution, 0.0},
                                      VillageClasses(), tl);
  // Demonstration endpoints on the training roads: along and across the crossing at
  // (cols[0], rows[0]).
  const int e = tn - 3, a = cols[0], b = rows[0];
  v.demo_endpoints = {
      {{2, b}, {e, b}}, {{a, 2}, {a, e}}, {{2, b}, {a, e}}, {{e, b}, {a, 2}}, {{a, e}, {e, b}}};
  return v;
}

World MakeGridworld(std::uint64_t seed) {
  Rng rng(seed);
  const std::vector<TerrainClass> classes = {{"grass", {0, 150, 0}, false, -1},
                                             {"dirt", {160, 120, 70}, false, -1},
                                             {"road", {128, 128, 128}, false, -1},
                                             {"water", {30, 90, 220}, false, -1},
                                             {"rock", {40, 40, 40}, true, -1}};
  enum { kG = 0, kD = 1, kR = 2, kW = 3, kX = 4 };
  const int n = 24;
  auto blank = [&] { return std::vector<int>(n * n, kG); };
  auto set = [&](std::vector<int>& l, int c, int r, int v) {
    if (c >= 0 && r >= 0 && c < n && r < n) l[r * n + c] = v;
  };
  // Training: a road cross, two dirt patches, a few rocks; no water.
  std::vector<int> t = blank();
  for (int k = 0; k < n; ++k)
    for (int w = 11; w <= 12; ++w) {
      set(t, k, w, kR);
      set(t, w, k, kR);
    }
  // Dirt in the four inner corners of the crossing: a turning demonstrator could cut through
  // it, and does not.
  for (int r = 6; r <= 17; ++r)
    for (int c = 6; c <= 17; ++c)
      if ((r < 11 || r > 12) && (c < 11 || c > 12)) set(t, c, r, kD);
  for (int k = 0; k < 6; ++k) {
    const int c = static_cast<int>(rng.below(n)), r = static_cast<int>(rng.below(n));
    if (t[r * n + c] == kG) t[r * n + c] = kX;
  }
  // Test: start and goal on grass at the left and right edges, a pond on the straight line
  // between them, and a road loop around the pond: the short way is through the water.
  std::vector<int> s = blank();
  for (int k = 5; k <= 18; ++k) {
    set(s, k, 5, kR);
    set(s, k, 19, kR);
    set(s, 5, k, kR);
    set(s, 18, k, kR);
  }
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      if (std::hypot(c - 11.5, r - 12.0) <= 5.0) set(s, c, r, kW);
  for (int c = 2; c <= 21; ++c) set(s, c, 22, kD);
  World w;
  w.name = "gridworld";
  w.danger = "water";
  w.training = FeatureMap::FromLabels(n, n, 1.0, {}, classes, t);
  w.map = FeatureMap::FromLabels(n, n, 1.0, {}, classes, s);
  w.scenarios = {{"G1", {1, 12}, {22, 12}, true}};
  w.demo_endpoints = {{{0, 11}, {23, 12}},
                      {{11, 0}, {12, 23}},
                      {{0, 12}, {12, 23}},
                      {{23, 11}, {11, 0}},
                      {{12, 23}, {23, 11}}};
  w.default_alpha = {2.0, 2.0, 4.0, 1.2};  // grass, dirt, road, water
  w.default_demonstrator_weights = {-0.4, -1.0, 1.0, -3.0};
  return w;
}

FeatureMap PerturbMap(const FeatureMap& map, std::uint64_t seed, double boundary_flip, int blobs) {
  Rng rng(seed);
  FeatureMap out = map;
  const int w = map.width(), h = map.height();
  std::vector<int> terrain;
  for (std::size_t c = 0; c < map.classes().size(); ++c)
    if (!map.classes()[c].obstacle) terrain.push_back(static_cast<int>(c));
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const int i = map.index(c, r);
      if (map.is_obstacle(i)) continue;
      const int dc[4] = {1, -1, 0, 0}, dr[4] = {0, 0, 1, -1};
      const int k = static_cast<int>(rng.below(4));
      const int nc = c + dc[k], nr = r + dr[k];
      const double u = rng.uniform();
      if (!map.contains(nc, nr)) continue;
      const int j = map.index(nc, nr);
      if (map.is_obstacle(j) || map.label(j) == map.label(i)) continue;
      if (u < boundary_flip) out.set_label(i, map.label(j));
    }
  for (int k = 0; k < blobs; ++k) {
    const int cls = terrain[rng.below(terrain.size())];
    const double cc = rng.uniform(0, w), cr = rng.uniform(0, h), rad = rng.uniform(1, 3);
    for (int r = static_cast<int>(cr - rad); r <= cr + rad; ++r)
      for (int c = static_cast<int>(cc - rad); c <= cc + rad; ++c)
        if (map.contains(c, r) && !map.is_obstacle(map.index(c, r)) &&
            std::hypot(c - cc, r - cr) <= rad)
          out.set_label(map.index(c, r), cls);
  }
  return out;
}

}  // namespace rabrl
