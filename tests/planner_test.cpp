#include "rabrl/planner.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rabrl/error.h"
#include "rabrl/random.h"
#include "test_util.h"

namespace rabrl {
namespace {

// Bellman-Ford to a fixed point: an oracle independent of any priority queue.
std::vector<double> BellmanFord(const Costmap& cm, int goal) {
  std::vector<double> d(cm.cost.size(), INFINITY);
  d[goal] = 0.0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int s = 0; s < static_cast<int>(d.size()); ++s) {
      if (cm.is_lethal(s)) continue;
      for (const Move& m : kMoves) {
        if (!MoveAllowed(cm, s % cm.width, s / cm.width, m)) continue;
        const int t = s + m.drow * cm.width + m.dcol;
        const double v = m.length * cm.resolution * cm.cost[t] + d[t];
        if (v < d[s] - 1e-12) {
          d[s] = v;
          changed = true;
        }
      }
    }
  }
  return d;
}

}  // namespace

TEST(Planner, AStarMatchesBellmanFordOnRandomCostmaps) {
  Rng rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int w = 12, h = 9;
    Costmap cm{w, h, 0.5, {}, std::vector<double>(w * h), 2.0, 0.0};
    for (auto& c : cm.cost) c = rng.uniform() < 0.2 ? Costmap::kLethal : 1.0 + 3.0 * rng.uniform();
    const int s = 0, g = w * h - 1;
    cm.cost[s] = cm.cost[g] = 1.5;
    const auto d = BellmanFord(cm, g);
    if (!std::isfinite(d[s])) {
      EXPECT_THROW(PlanPath(cm, {0, 0}, {w - 1, h - 1}), Error);
      continue;
    }
    const PlanResult p = PlanPath(cm, {0, 0}, {w - 1, h - 1});
    EXPECT_NEAR(p.cost, d[s], 1e-9);
    const auto ctg = CostToGo(cm, {w - 1, h - 1});
    for (int i = 0; i < w * h; ++i) {
      if (std::isfinite(d[i])) {
        EXPECT_NEAR(ctg[i], d[i], 1e-9);
      } else {
        EXPECT_TRUE(std::isinf(ctg[i]));
      }
    }
    // The path is a sequence of legal moves whose costs add up to p.cost.
    double c = 0.0;
    for (std::size_t k = 1; k < p.cells.size(); ++k) {
      const int a = p.cells[k - 1], b = p.cells[k];
      const int dc = b % w - a % w, dr = b / w - a / w;
      ASSERT_LE(std::abs(dc), 1);
      ASSERT_LE(std::abs(dr), 1);
      bool legal = false;
      for (const Move& m : kMoves)
        if (m.dcol == dc && m.drow == dr) legal = MoveAllowed(cm, a % w, a / w, m);
      ASSERT_TRUE(legal);
      c += (dc && dr ? std::sqrt(2.0) : 1.0) * 0.5 * cm.cost[b];
    }
    EXPECT_NEAR(c, p.cost, 1e-9);
  }
}

// C(xi) in cell lengths, by hand on a 3 x 2 map at 0.5 m: the path (0,0) -> (1,0) -> (2,1) costs 1
// x cost(1,0) + sqrt 2 x cost(2,1); the planner's cost is the same sum in metres.
TEST(Planner, PathCostIsTheModelsCostInCellLengths) {
  Costmap cm;
  cm.width = 3;
  cm.height = 2;
  cm.resolution = 0.5;
  cm.cost = {2.0, 3.0, 7.0, 5.0, 4.0, 2.5};
  const std::vector<int> cells = {0, 1, 5};
  EXPECT_DOUBLE_EQ(PathCost(cm, cells), 3.0 + std::sqrt(2.0) * 2.5);
  EXPECT_EQ(PathCost(cm, {4}), 0.0);
  const PlanResult plan = PlanPath(cm, {0, 0}, {2, 1});
  EXPECT_NEAR(PathCost(cm, plan.cells), plan.cost / cm.resolution, 1e-12);
}

TEST(Planner, NoCornerCutting) {
  // The only diagonal from (0,1) to (1,0) passes the corner of obstacle (0,0) and (1,1).
  const FeatureMap m = test::CharMap({"#.", ".#"});
  EXPECT_THROW(PlanPath(UniformCostmap(m), {0, 1}, {1, 0}), Error);
  const FeatureMap open = test::CharMap({"#..", "..."});
  const PlanResult p = PlanPath(UniformCostmap(open), {0, 1}, {1, 0});
  EXPECT_DOUBLE_EQ(p.length, 2.0);  // around the corner, not sqrt 2
}

TEST(Planner, ErrorsOnBadEndpoints) {
  const FeatureMap m = test::CharMap({"..#", "..#", "##."});
  const Costmap cm = UniformCostmap(m);
  EXPECT_THROW(PlanPath(cm, {0, 0}, {2, 2}), Error);   // unreachable
  EXPECT_THROW(PlanPath(cm, {0, 0}, {2, 0}), Error);   // goal in obstacle
  EXPECT_THROW(PlanPath(cm, {-1, 0}, {1, 1}), Error);  // off the map
  // Cells named in the inputs' world coordinates first (1 m cells, origin 0, 3 rows: the cell
  // (col 2, row 2) has its centre at (2.5, 0.5)).
  EXPECT_EQ(test::ErrorOf([&] {
              PlanPath(cm, {0, 0}, {2, 2});
            }),
            "goal (x 2.5, y 0.5 m; col 2, row 2 from the top) is unreachable from start (x 0.5, y "
            "2.5 m; col 0, row 0 from the top)");
  EXPECT_NE(test::ErrorOf([&] {
              PlanPath(cm, {0, 0}, {2, 0});
            }).find("goal (x 2.5, y 2.5 m; col 2, row 0 from the top) is in an obstacle"),
            std::string::npos);
}

TEST(Planner, DeterministicTies) {
  const FeatureMap m = test::CharMap({".....", ".....", "....."});
  const Costmap cm = UniformCostmap(m);
  const auto a = PlanPath(cm, {0, 0}, {4, 2});
  const auto b = PlanPath(cm, {0, 0}, {4, 2});
  EXPECT_EQ(a.cells, b.cells);
  EXPECT_NEAR(a.length, 2 + 2 * std::sqrt(2.0), 1e-12);
}

}  // namespace rabrl
