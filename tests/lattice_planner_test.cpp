// The lattice planner against first principles: an exhaustive Dijkstra over the same lattice,
// the edge cost against a numerical integral of the costmap along the primitive, path lengths
// against the Dubins shortest length (an oracle written here, checked by simulating its path),
// obstacle inflation against a brute-force distance check.
#include "rabrl/lattice_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <queue>

#include "rabrl/dubins.h"
#include "rabrl/error.h"
#include "rabrl/random.h"
#include "rabrl/reeds_shepp.h"
#include "reeds_shepp_oracle.h"
#include "test_util.h"

namespace rabrl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

Costmap RandomCostmap(int w, int h, double res, double obstacles, Rng& rng) {
  Costmap cm;
  cm.width = w;
  cm.height = h;
  cm.resolution = res;
  cm.cost.resize(w * h);
  for (double& c : cm.cost)
    c = rng.uniform() < obstacles ? Costmap::kLethal : 1.0 + 4.0 * rng.uniform();
  return cm;
}

MotionPrimitiveSet Primitives(double radius, double res, int headings = 16, int change = 2) {
  PrimitiveGeneratorOptions o;
  o.turning_radius = radius;
  o.resolution = res;
  o.num_headings = headings;
  o.max_heading_change = change;
  return GeneratePrimitives(o);
}

// n x n cells at `res`, every cell cost 1.
Costmap EmptyCostmap(int n, double res) {
  Costmap cm;
  cm.width = cm.height = n;
  cm.resolution = res;
  cm.cost.assign(static_cast<std::size_t>(n) * n, 1.0);
  return cm;
}

LatticePose CellPose(const Costmap& cm, int col, int row, double yaw) {
  return {cm.origin.x + (col + 0.5) * cm.resolution,
          cm.origin.y + (cm.height - 1 - row + 0.5) * cm.resolution, yaw};
}

using PosePairs = std::vector<std::pair<LatticePose, LatticePose>>;

// 200 pose pairs at the set's headings, cells `margin` or more from the edge, between min_d and
// max_d metres apart (the same rng, the same pairs).
PosePairs RandomPairs(const Costmap& cm, const MotionPrimitiveSet& set, int margin, double min_d,
                      double max_d, Rng& rng) {
  const auto span = static_cast<std::uint64_t>(cm.width - 2 * margin);
  const auto n = static_cast<std::uint64_t>(set.num_headings());
  PosePairs pairs;
  while (pairs.size() < 200) {
    const LatticePose s =
        CellPose(cm, margin + static_cast<int>(rng.below(span)),
                 margin + static_cast<int>(rng.below(span)), set.heading_angles[rng.below(n)]);
    const LatticePose g =
        CellPose(cm, margin + static_cast<int>(rng.below(span)),
                 margin + static_cast<int>(rng.below(span)), set.heading_angles[rng.below(n)]);
    const double d = std::hypot(s.x - g.x, s.y - g.y);
    if (d >= min_d && d <= max_d) pairs.push_back({s, g});
  }
  return pairs;
}

// Each pair's lattice path length over `oracle`'s, sorted; two threads, a planner each.
template <typename Oracle>
std::vector<double> LengthRatios(const Costmap& cm, const MotionPrimitiveSet& set,
                                 const LatticePlannerOptions& options, const PosePairs& pairs,
                                 const Oracle& oracle) {
  std::vector<double> ratio(pairs.size());
#pragma omp parallel num_threads(2)
  {
    LatticePlanner lp(cm, set, options);
#pragma omp for schedule(dynamic)
    for (std::size_t k = 0; k < pairs.size(); ++k)
      ratio[k] =
          lp.Plan(pairs[k].first, pairs[k].second).length / oracle(pairs[k].first, pairs[k].second);
  }
  std::sort(ratio.begin(), ratio.end());
  return ratio;
}

// Plain Dijkstra over every state from the start states; the cheapest goal state's cost.
double ExhaustiveCost(const LatticePlanner& lp, const std::vector<int>& starts,
                      const std::function<bool(int)>& is_goal) {
  std::vector<double> d(lp.num_states(), kInf);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  for (int s : starts) {
    d[s] = 0;
    open.push({0, s});
  }
  std::vector<LatticePlanner::Edge> edges;
  double best = kInf;
  while (!open.empty()) {
    auto [dist, s] = open.top();
    open.pop();
    if (dist > d[s]) continue;
    if (is_goal(s)) best = std::min(best, dist);
    lp.Successors(s, &edges);
    for (const auto& e : edges)
      if (dist + e.cost < d[e.to]) {
        d[e.to] = dist + e.cost;
        open.push({d[e.to], e.to});
      }
  }
  return best;
}

struct Case {
  const char* name;
  LatticePlannerOptions options;
  bool any_goal_heading;
  bool uniform = false;  // every free cell costs 1: the curve bounds bind more often
};

TEST(LatticePlanner, CheapestPathMatchesExhaustiveDijkstra) {
  LatticePlannerOptions plain, penalties, reverse, tolerant;
  penalties.turn_penalty = 1.3;
  penalties.change_penalty = 2.0;
  reverse.allow_reverse = true;
  reverse.reverse_penalty = 1.5;
  tolerant.goal_tolerance = 0.35;
  tolerant.yaw_tolerance = 0.5;
  const Case cases[] = {{"plain", plain, false},
                        {"penalties", penalties, false},
                        {"reverse", reverse, false},
                        {"reverse, uniform", reverse, false, true},
                        {"forward, uniform", plain, false, true},
                        {"tolerant", tolerant, false},
                        {"any heading", plain, true}};
  Rng rng(7);
  constexpr int kW = 28, kH = 24;
  const MotionPrimitiveSet set = Primitives(0.5, 0.25);
  int compared = 0;
  for (const Case& c : cases)
    for (int trial = 0; trial < 10; ++trial) {
      Costmap cm = RandomCostmap(kW, kH, 0.25, 0.08, rng);
      if (c.uniform)
        for (double& v : cm.cost)
          if (v != Costmap::kLethal) v = 1.0;
      LatticePlanner lp(cm, set, c.options);
      ASSERT_EQ(lp.uses_reeds_shepp_heuristic(), c.options.allow_reverse);
      ASSERT_EQ(lp.uses_dubins_heuristic(), !c.options.allow_reverse);
      const int sc = static_cast<int>(rng.below(kW)), sr = static_cast<int>(rng.below(kH)),
                gc = static_cast<int>(rng.below(kW)), gr = static_cast<int>(rng.below(kH));
      const int sh = static_cast<int>(rng.below(16)), gh = static_cast<int>(rng.below(16));
      const int s = sr * kW + sc, g = gr * kW + gc;
      if (cm.is_lethal(s) || cm.is_lethal(g) || s == g) continue;
      const double gyaw = c.any_goal_heading ? std::nan("") : set.heading_angles[gh];
      const LatticePose start = CellPose(cm, sc, sr, set.heading_angles[sh]);
      const LatticePose goal = CellPose(cm, gc, gr, gyaw);
      const int start_heading = lp.NearestHeading(start.yaw);
      const int goal_heading = c.any_goal_heading ? -1 : lp.NearestHeading(gyaw);
      const auto& angles = set.heading_angles;
      auto is_goal = [&](int st) {
        const int cell = lp.cell_of(st), h = lp.heading_of(st);
        const double dx = (cell % kW - gc) * 0.25, dy = (cell / kW - gr) * 0.25;
        const bool near = cell == g || std::hypot(dx, dy) <= c.options.goal_tolerance + 1e-9;
        const bool heading =
            c.any_goal_heading || h == goal_heading ||
            std::abs(std::remainder(angles[h] - gyaw, 2 * kPi)) <= c.options.yaw_tolerance + 1e-12;
        return near && heading;
      };
      const std::vector<int> starts{lp.state(s, start_heading, 0)};
      const double oracle = ExhaustiveCost(lp, starts, is_goal);
      double got = kInf;
      try {
        got = lp.Plan(start, goal).cost;
      } catch (const Error& e) {
        EXPECT_EQ(oracle, kInf) << c.name << ": " << e.what();
        continue;
      }
      ASSERT_LT(oracle, kInf) << c.name;
      EXPECT_NEAR(got, oracle, 1e-9 * oracle) << c.name << " trial " << trial;
      ++compared;
    }
  EXPECT_GE(compared, 20);
}

// The heading-free bound (the per-cell heuristic of a cheapest-path search): consistent along
// every lattice edge of every state, and at the start and at random cells no more than the
// exhaustive Dijkstra's cheapest cost to the goal cell from any heading there.
TEST(LatticePlanner, HeadingFreeBoundIsAConsistentLowerBound) {
  LatticePlannerOptions plain, penalties, reverse;
  penalties.turn_penalty = 1.3;
  penalties.change_penalty = 2.0;
  reverse.allow_reverse = true;
  reverse.reverse_penalty = 1.5;
  Rng rng(11);
  constexpr int kW = 28, kH = 24;
  const MotionPrimitiveSet set = Primitives(0.5, 0.25);
  int edges_checked = 0, bounds_checked = 0;
  for (const LatticePlannerOptions& o : {plain, penalties, reverse})
    for (int trial = 0; trial < 6; ++trial) {
      const Costmap cm = RandomCostmap(kW, kH, 0.25, 0.08, rng);
      LatticePlanner lp(cm, set, o);
      ASSERT_TRUE(lp.uses_heading_free_bound());
      const int s = static_cast<int>(rng.below(kW * kH)), g = static_cast<int>(rng.below(kW * kH));
      if (cm.is_lethal(s) || cm.is_lethal(g) || s == g) continue;
      const std::vector<double> bound = lp.CellCostToGoBound(s, {g});
      ASSERT_EQ(bound[g], 0.0);
      std::vector<LatticePlanner::Edge> edges;
      for (int c = 0; c < kW * kH; ++c) {
        if (cm.is_lethal(c)) continue;
        for (int h = 0; h < lp.num_headings(); ++h)
          for (int t = 0; t < lp.turns(); ++t) {
            lp.Successors(lp.state(c, h, t), &edges);
            for (const auto& e : edges) {
              if (bound[e.cell] == kInf) continue;
              EXPECT_LE(bound[c], e.cost + bound[e.cell] + 1e-9 * (1 + bound[c])) << c;
              ++edges_checked;
            }
          }
      }
      auto is_goal = [&](int st) { return lp.cell_of(st) == g; };
      for (int k = 0; k < 4; ++k) {
        const int c = k == 0 ? s : static_cast<int>(rng.below(kW * kH));
        if (cm.is_lethal(c)) continue;
        std::vector<int> starts;
        for (int h = 0; h < lp.num_headings(); ++h) starts.push_back(lp.state(c, h, 0));
        const double cheapest = ExhaustiveCost(lp, starts, is_goal);
        EXPECT_LE(bound[c], cheapest * (1 + 1e-9)) << "cell " << c;
        if (cheapest == kInf) continue;
        ++bounds_checked;
      }
    }
  EXPECT_GT(edges_checked, 100000);
  EXPECT_GE(bounds_checked, 30);
}

// The edge cost: sum over the crossed cells of length x cost, against the midpoint rule with
// 20000 samples per polyline segment (error below 1e-4 of a cell per boundary crossing).
TEST(LatticePlanner, EdgeCostIsTheIntegralAlongThePrimitive) {
  Rng rng(3);
  const Costmap cm = RandomCostmap(40, 40, 0.1, 0.0, rng);
  for (const auto& set : {Primitives(1.0, 0.1), Primitives(0.35, 0.1, 32, 3)}) {
    LatticePlanner lp(cm, set);
    std::vector<LatticePlanner::Edge> edges;
    const int cell = 20 * 40 + 20;
    for (int h = 0; h < lp.num_headings(); ++h) {
      lp.Successors(lp.state(cell, h), &edges);
      for (const auto& e : edges) {
        const auto& m = lp.motions()[e.motion];
        double x = 20.5, y = 20.5, integral = 0;
        for (const PrimitivePose& q : m.poses) {
          const double nx = 20.5 + q.x / 0.1, ny = 20.5 - q.y / 0.1;
          const int n = 20000;
          const double ds = std::hypot(nx - x, ny - y) / n;
          for (int k = 0; k < n; ++k) {
            const double t = (k + 0.5) / n;
            const int c = static_cast<int>(std::floor(x + t * (nx - x)));
            const int r = static_cast<int>(std::floor(y + t * (ny - y)));
            integral += ds * cm.cost[r * 40 + c];
          }
          x = nx;
          y = ny;
        }
        EXPECT_NEAR(e.cost, integral, 1e-3) << "motion " << e.motion;
      }
    }
  }
}

// ---- Dubins, written independently: every word's junction headings from the geometry of its
// circles and tangents, each candidate kept only when simulating its three segments ends at the
// goal pose.
struct Seg {
  char kind;      // 'L', 'R', 'S'
  double amount;  // angle (rad) or length
};

std::array<double, 3> Simulate(std::array<double, 3> p, const std::vector<Seg>& segs, double r) {
  for (const Seg& s : segs) {
    double &x = p[0], &y = p[1], &t = p[2];
    if (s.kind == 'S') {
      x += s.amount * std::cos(t);
      y += s.amount * std::sin(t);
    } else if (s.kind == 'L') {
      const double cx = x - r * std::sin(t), cy = y + r * std::cos(t);
      t += s.amount;
      x = cx + r * std::sin(t);
      y = cy - r * std::cos(t);
    } else {
      const double cx = x + r * std::sin(t), cy = y - r * std::cos(t);
      t -= s.amount;
      x = cx - r * std::sin(t);
      y = cy + r * std::cos(t);
    }
  }
  return p;
}

double Turn(char kind, double from, double to) {  // arc angle in [0, 2 pi) from heading to heading
  double a = kind == 'L' ? to - from : from - to;
  a = std::fmod(a, 2 * kPi);
  return a < 0 ? a + 2 * kPi : a;
}

double OracleDubins(std::array<double, 3> a, std::array<double, 3> b, double r) {
  auto centre = [&](const std::array<double, 3>& p, char k) {
    const double s = k == 'L' ? 1 : -1;
    return std::array<double, 2>{p[0] - s * r * std::sin(p[2]), p[1] + s * r * std::cos(p[2])};
  };
  double best = kInf;
  auto try_path = [&](const std::vector<Seg>& segs) {
    for (const Seg& s : segs)
      if (!std::isfinite(s.amount) || s.amount < 0) return;
    const auto e = Simulate(a, segs, r);
    if (std::hypot(e[0] - b[0], e[1] - b[1]) > 1e-6 ||
        std::abs(std::remainder(e[2] - b[2], 2 * kPi)) > 1e-6)
      return;
    double len = 0;
    for (const Seg& s : segs) len += s.kind == 'S' ? s.amount : r * s.amount;
    best = std::min(best, len);
  };
  for (char k0 : {'L', 'R'})
    for (char k1 : {'L', 'R'}) {
      const auto c0 = centre(a, k0), c1 = centre(b, k1);
      const double dx = c1[0] - c0[0], dy = c1[1] - c0[1], d = std::hypot(dx, dy);
      const double phi = std::atan2(dy, dx);
      if (k0 == k1) {  // outer tangent: the straight runs parallel to c0 -> c1
        try_path({{k0, Turn(k0, a[2], phi)}, {'S', d}, {k1, Turn(k1, phi, b[2])}});
      } else if (d >= 2 * r) {  // inner tangent, either side
        const double len = std::sqrt(d * d - 4 * r * r), off = std::asin(2 * r / d);
        for (double dir : {phi + off, phi - off})
          try_path({{k0, Turn(k0, a[2], dir)}, {'S', len}, {k1, Turn(k1, dir, b[2])}});
      }
      if (k0 == k1 && d <= 4 * r && d > 0) {  // CCC: a middle circle of the other sense
        const char km = k0 == 'L' ? 'R' : 'L';
        const double h = std::sqrt(std::max(0.0, 4 * r * r - d * d / 4));
        for (double side : {1.0, -1.0}) {
          const double mx = c0[0] + dx / 2 - side * h * dy / d,
                       my = c0[1] + dy / 2 + side * h * dx / d;
          // Headings at the two tangent points (midpoints between the centres).
          auto heading_at = [&](double px, double py, double cx, double cy, char k) {
            return std::atan2(py - cy, px - cx) + (k == 'L' ? kPi / 2 : -kPi / 2);
          };
          const double p1x = (c0[0] + mx) / 2, p1y = (c0[1] + my) / 2;
          const double p2x = (c1[0] + mx) / 2, p2y = (c1[1] + my) / 2;
          const double h1 = heading_at(p1x, p1y, c0[0], c0[1], k0);
          const double h2 = heading_at(p2x, p2y, mx, my, km);
          try_path({{k0, Turn(k0, a[2], h1)}, {km, Turn(km, h1, h2)}, {k1, Turn(k1, h2, b[2])}});
        }
      }
    }
  return best;
}

TEST(LatticePlanner, DubinsLengthMatchesAnIndependentConstruction) {
  Rng rng(11);
  for (int k = 0; k < 500; ++k) {
    const std::array<double, 3> a{rng.uniform() * 10, rng.uniform() * 10, rng.uniform() * 2 * kPi};
    const std::array<double, 3> b{rng.uniform() * 10, rng.uniform() * 10, rng.uniform() * 2 * kPi};
    const double r = 0.3 + 2 * rng.uniform();
    const double oracle = OracleDubins(a, b, r);
    ASSERT_LT(oracle, kInf);
    EXPECT_NEAR(DubinsLength(a[0], a[1], a[2], b[0], b[1], b[2], r), oracle, 1e-9 * (1 + oracle));
  }
}

// On an empty uniform map: every lattice path is at least the Dubins length (the lattice's
// curves are Dubins-feasible) and close to it; and its poses follow its primitives exactly.
TEST(LatticePlanner, PathsOnAnEmptyMapAreNearDubinsAndFollowTheirPrimitives) {
  const double res = 0.1, radius = 1.0;
  const MotionPrimitiveSet set = Primitives(radius, res, 16, 4);
  const Costmap cm = EmptyCostmap(200, res);
  LatticePlanner lp(cm, set);
  ASSERT_TRUE(lp.uses_dubins_heuristic());
  Rng rng(5);
  std::vector<double> ratio;
  while (ratio.size() < 200) {
    const int c0 = 40 + static_cast<int>(rng.below(120)),
              r0 = 40 + static_cast<int>(rng.below(120));
    const int c1 = 40 + static_cast<int>(rng.below(120)),
              r1 = 40 + static_cast<int>(rng.below(120));
    const LatticePose s = CellPose(cm, c0, r0, set.heading_angles[static_cast<int>(rng.below(16))]);
    const LatticePose g = CellPose(cm, c1, r1, set.heading_angles[static_cast<int>(rng.below(16))]);
    if (std::hypot(s.x - g.x, s.y - g.y) < 3.0) continue;
    const LatticePlanResult path = lp.Plan(s, g);
    const double dubins = DubinsLength(s.x, s.y, s.yaw, g.x, g.y, g.yaw, radius);
    ASSERT_GE(path.length, dubins * (1 - 1e-9));
    ratio.push_back(path.length / dubins);
    // Uniform cost 1: the cost is the polyline's length in cells.
    EXPECT_NEAR(path.cost * res, path.length, 2e-3 * path.length);
    // Poses: the start, then each step's primitive's poses from the cell it starts at.
    std::size_t at = 1;
    double x = path.poses[0].x, y = path.poses[0].y, yaw = path.poses[0].yaw;
    for (const LatticeStep& step : path.steps) {
      const MotionPrimitive& p = set.primitives[step.primitive];
      ASSERT_FALSE(step.reverse);
      EXPECT_NEAR(std::remainder(set.heading_angles[p.start_heading] - yaw, 2 * kPi), 0, 1e-12);
      for (const PrimitivePose& q : p.poses) {
        ASSERT_LT(at, path.poses.size());
        EXPECT_NEAR(path.poses[at].x, x + q.x, 1e-9);
        EXPECT_NEAR(path.poses[at].y, y + q.y, 1e-9);
        EXPECT_NEAR(path.poses[at].yaw, q.yaw, 1e-9);
        ++at;
      }
      x = path.poses[at - 1].x;
      y = path.poses[at - 1].y;
      yaw = path.poses[at - 1].yaw;
    }
    EXPECT_EQ(at, path.poses.size());
    EXPECT_NEAR(path.poses.back().x, g.x, 1e-9);
    EXPECT_NEAR(path.poses.back().y, g.y, 1e-9);
  }
  std::sort(ratio.begin(), ratio.end());
  // 16 headings at R = 10 cells: median within 2% of Dubins, 90% within 5% (docs/planning.md).
  std::printf("lattice / Dubins length: median %.4f, 90th percentile %.4f, max %.4f\n", ratio[100],
              ratio[180], ratio.back());
  EXPECT_LE(ratio[100], 1.02);
  EXPECT_LE(ratio[180], 1.05);
  EXPECT_LE(ratio.back(), 1.2);
}

// Within 1% of Dubins: 64 headings and turns of up to 16 headings (90 degrees) at R = 20 cells
// (1 m at 5 cm, nav2's default resolution), 200 random pose pairs 8 to 12 R apart on an empty
// map. Measured: median 0.15%, worst 0.58% (at R = 10 cells the worst was 1.5%: the turns' ends
// on cell centres cost more where the cells are coarser). Two threads, about 50 s.
TEST(LatticePlanner, SixtyFourHeadingPathsAreWithinOnePercentOfDubins) {
  const double res = 0.05, radius = 1.0;
  const MotionPrimitiveSet set = Primitives(radius, res, 64, 16);
  const Costmap cm = EmptyCostmap(400, res);
  Rng rng(9);
  const PosePairs pairs = RandomPairs(cm, set, 50, 8 * radius, 12 * radius, rng);
  const std::vector<double> ratio =
      LengthRatios(cm, set, {}, pairs, [&](const auto& s, const auto& g) {
        return DubinsLength(s.x, s.y, s.yaw, g.x, g.y, g.yaw, radius);
      });
  std::printf("64 headings: lattice / Dubins length: min %.4f, median %.4f, max %.4f\n", ratio[0],
              ratio[100], ratio.back());
  EXPECT_GE(ratio.front(), 1 - 1e-9);
  EXPECT_LE(ratio[100], 1.005);
  EXPECT_LE(ratio.back(), 1.01);  // every pair within 1%
}

// The Reeds-Shepp oracle itself: never above Dubins (forward paths are Reeds-Shepp paths), never
// below the straight line, the same both ways (a path reversed is a path).
TEST(LatticePlanner, ReedsSheppOracleIsConsistent) {
  Rng rng(13);
  for (int k = 0; k < 500; ++k) {
    const double x0 = 10 * rng.uniform(), y0 = 10 * rng.uniform(), a0 = 2 * kPi * rng.uniform();
    const double x1 = 10 * rng.uniform(), y1 = 10 * rng.uniform(), a1 = 2 * kPi * rng.uniform();
    const double r = 0.5 + rng.uniform();
    const double rs = test::rs::Length(x0, y0, a0, x1, y1, a1, r);
    ASSERT_LT(rs, kInf);
    EXPECT_LE(rs, DubinsLength(x0, y0, a0, x1, y1, a1, r) + 1e-9);
    EXPECT_GE(rs, std::hypot(x1 - x0, y1 - y0) - 1e-9);
    EXPECT_NEAR(rs, test::rs::Length(x1, y1, a1, x0, y0, a0, r), 1e-9 * (1 + rs));
  }
}

// The library's Reeds-Shepp length (src/reeds_shepp.cpp, built from the turning circles'
// geometry) against the oracle's closed forms: equal to 1e-9 on random poses; where two turning
// circles coincide (poses on cell centres at multiples of pi / 8, an integer radius: the
// lattice's own case) never above the oracle and within 2e-5 R below it.
TEST(LatticePlanner, ReedsSheppLengthMatchesTheClosedForms) {
  Rng rng(17);
  for (int k = 0; k < 30000; ++k) {
    const double span = k % 3 == 0 ? 2.0 : (k % 3 == 1 ? 6.0 : 20.0);
    auto coord = [&] { return span * (2 * rng.uniform() - 1); };
    const double x0 = coord(), y0 = coord(), a0 = 4 * kPi * (rng.uniform() - 0.5);
    const double x1 = coord(), y1 = coord(), a1 = 4 * kPi * (rng.uniform() - 0.5);
    const double r = 0.5 + rng.uniform();
    const double oracle = test::rs::Length(x0, y0, a0, x1, y1, a1, r);
    ASSERT_NEAR(ReedsSheppLength(x0, y0, a0, x1, y1, a1, r), oracle, 1e-9 * (1 + oracle))
        << x0 << " " << y0 << " " << a0 << " -> " << x1 << " " << y1 << " " << a1 << " r " << r;
  }
  int coincident = 0;
  for (int k = 0; k < 20000; ++k) {
    auto cell = [&] { return static_cast<double>(rng.below(9)) - 4.0; };
    auto heading = [&] { return kPi / 8 * static_cast<double>(rng.below(16)); };
    const double x0 = cell(), y0 = cell(), a0 = heading(), x1 = cell(), y1 = cell(), a1 = heading();
    const double oracle = test::rs::Length(x0, y0, a0, x1, y1, a1, 1.0);
    const double got = ReedsSheppLength(x0, y0, a0, x1, y1, a1, 1.0);
    ASSERT_LE(got, oracle + 1e-9 * (1 + oracle));
    ASSERT_GE(got, oracle - 2e-5);
    coincident += got < oracle - 1e-9;
  }
  EXPECT_GT(coincident, 20);  // the coincident case did occur (44 times)
}

// With reverse: 200 random pose pairs 8 to 12 R apart on an empty map, 16 headings, R = 5 cells;
// every lattice path is at least the Reeds-Shepp length (its curves are Reeds-Shepp-feasible).
// 200 pose pairs 8 to 12 R apart on an empty n x n map (cells `margin` from its edge), planned
// with reverse: each lattice path length over the oracle's Reeds-Shepp length, sorted.
std::vector<double> ReedsSheppRatios(double res, double radius, int headings, int change, int n,
                                     int margin, std::uint64_t seed) {
  const MotionPrimitiveSet set = Primitives(radius, res, headings, change);
  const Costmap cm = EmptyCostmap(n, res);
  LatticePlannerOptions o;
  o.allow_reverse = true;
  Rng rng(seed);
  const PosePairs pairs = RandomPairs(cm, set, margin, 8 * radius, 12 * radius, rng);
  return LengthRatios(cm, set, o, pairs, [&](const auto& s, const auto& g) {
    return test::rs::Length(s.x, s.y, s.yaw, g.x, g.y, g.yaw, radius);
  });
}

TEST(LatticePlanner, ReversePathsAreNearReedsShepp) {
  const std::vector<double> ratio = ReedsSheppRatios(0.2, 1.0, 16, 4, 120, 20, 21);
  std::printf(
      "16 headings with reverse: lattice / Reeds-Shepp length: min %.4f, median %.4f, "
      "95th percentile %.4f, max %.4f\n",
      ratio[0], ratio[100], ratio[190], ratio.back());
  EXPECT_GE(ratio.front(), 1 - 1e-9);
  EXPECT_LE(ratio[100], 1.02);    // measured 1.013
  EXPECT_LE(ratio.back(), 1.08);  // measured 1.046
}

// Within 1% of Reeds-Shepp: 64 headings and turns of up to 16 headings, 200 random pose pairs 8
// to 12 R apart on an empty map, driven either way, at R = 30 cells (1.5 m at 5 cm). At R = 20
// cells the worst of 200 was 1.15% (paths that turn by 100 to 180 degrees: the lattice's turns
// end on cell centres and take radii above R to get there, which costs more where the cells are
// coarser). Two threads, about 65 s.
TEST(LatticePlanner, SixtyFourHeadingReversePathsAreWithinOnePercentOfReedsShepp) {
  const std::vector<double> ratio = ReedsSheppRatios(0.05, 1.5, 64, 16, 600, 75, 23);
  std::printf(
      "64 headings with reverse: lattice / Reeds-Shepp length: min %.4f, median %.4f, max %.4f\n",
      ratio[0], ratio[100], ratio.back());
  EXPECT_GE(ratio.front(), 1 - 1e-9);
  EXPECT_LE(ratio[100], 1.005);
  EXPECT_LE(ratio.back(), 1.01);  // every pair within 1%
}

TEST(LatticePlanner, InflationMatchesBruteForce) {
  Rng rng(2);
  const Costmap cm = RandomCostmap(30, 25, 0.2, 0.05, rng);
  const double radius = 0.45;
  const Costmap out = InflateObstacles(cm, radius);
  for (int a = 0; a < 30 * 25; ++a) {
    bool near = false;
    for (int b = 0; b < 30 * 25 && !near; ++b)
      if (cm.is_lethal(b))
        near = std::hypot((a % 30 - b % 30) * 0.2, (a / 30 - b / 30) * 0.2) <= radius + 1e-9;
    EXPECT_EQ(out.is_lethal(a), near) << a;
    if (!near) {
      EXPECT_EQ(out.cost[a], cm.cost[a]);
    }
  }
}

TEST(LatticePlanner, ErrorsNameThePlace) {
  Rng rng(1);
  Costmap cm = RandomCostmap(20, 20, 0.25, 0.0, rng);
  cm.cost[5 * 20 + 5] = Costmap::kLethal;
  const auto set = Primitives(0.5, 0.25);
  EXPECT_NE(test::ErrorOf([&] {
              LatticePlanner(cm, Primitives(0.5, 0.1));
            }).find("rabrl primitives --resolution"),
            std::string::npos);
  LatticePlanner lp(cm, set);
  EXPECT_NE(test::ErrorOf([&] {
              lp.Plan({-1, 1, 0}, {2, 2, 0});
            }).find("start (-1.000000, 1.000000) m is off the map"),
            std::string::npos);
  const LatticePose wall = CellPose(cm, 5, 5, 0);
  EXPECT_NE(test::ErrorOf([&] {
              lp.Plan({1, 1, 0}, wall);
            }).find("is in an obstacle (col 5, row 5)"),
            std::string::npos);
  LatticePlannerOptions bad;
  bad.turn_penalty = 0.5;
  EXPECT_NE(test::ErrorOf([&] { LatticePlanner(cm, set, bad); }).find("--turn-penalty"),
            std::string::npos);
  // Reverse needs a heading at +pi of every heading; inflation that leaves no free cell.
  MotionPrimitiveSet three = set;
  three.heading_angles = {0.0, 2.0, 4.0};
  three.primitives = {set.primitives[0]};  // the straight along heading 0
  LatticePlannerOptions rev;
  rev.allow_reverse = true;
  EXPECT_NE(test::ErrorOf([&] { LatticePlanner(cm, three, rev); }).find("reverse needs"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { InflateObstacles(cm, 100.0); }).find("leaves no free cell"),
            std::string::npos);
  // A goal walled in: unreachable.
  Costmap walled = cm;
  for (int r = 9; r <= 11; ++r)
    for (int c = 9; c <= 11; ++c)
      if (r != 10 || c != 10) walled.cost[r * 20 + c] = Costmap::kLethal;
  LatticePlanner lw(walled, set);
  EXPECT_NE(test::ErrorOf([&] {
              lw.Plan({1, 1, 0}, CellPose(walled, 10, 10, 0));
            }).find("unreachable"),
            std::string::npos);
}

}  // namespace
}  // namespace rabrl
