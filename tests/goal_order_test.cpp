// Corridor orders (MakeCorridorOrder): the cells they hold, against shortest paths computed
// here, and the error bound on V at the start, against dense linear solves.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <vector>

#include "rabrl/robot_model.h"
#include "rabrl/soft_value_iteration.h"
#include "test_util.h"

namespace rabrl {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// theta*: 4 e^-x + 4 e^-(sqrt2 x) = 1, by bisection.
double Theta() {
  double lo = 1.0, hi = 3.0;
  for (int i = 0; i < 100; ++i) {
    const double x = 0.5 * (lo + hi);
    (4 * std::exp(-x) + 4 * std::exp(-std::sqrt(2.0) * x) > 1 ? lo : hi) = x;
  }
  return hi;
}

// Shortest path costs under the test's own moves (test::Moves, times tau), by Bellman-Ford:
// from `source` along the moves (forward) or to it (backward); paths stop at `stop` (its moves
// are not taken), -1 for none.
std::vector<double> Distances(const std::vector<std::vector<test::Edge>>& moves, double tau,
                              int source, bool forward, int stop) {
  std::vector<double> d(moves.size(), kInf);
  d[source] = 0.0;
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t x = 0; x < moves.size(); ++x)
      for (const test::Edge& e : moves[x]) {
        if (forward && static_cast<int>(x) != stop && d[x] + tau * e.cost < d[e.to]) {
          d[e.to] = d[x] + tau * e.cost;
          changed = true;
        }
        if (!forward && d[e.to] + tau * e.cost < d[x]) {
          d[x] = d[e.to] + tau * e.cost;
          changed = true;
        }
      }
  }
  return d;
}

// The first free cell at or after (col, row) in cell order.
int FreeCell(const FeatureMap& m, int col, int row) {
  int cell = m.index(col, row);
  while (m.is_obstacle(cell)) ++cell;
  return cell;
}

TEST(GoalOrder, CorridorHoldsTheCellsWithinReachInTheSoftOrder) {
  // E = {x : min over starts j of d_j(x) + d_g(x) - D_j <= 0}, D_j = (d_g(s_j) + m) / alpha,
  // alpha = 1 - theta* / (tau b): every such cell, and no cell whose soft key k (recomputed
  // here from the order: k(x) = -log sum over x's moves to earlier positions y of
  // e^-(c(x, y) + k(y)), at most d_g) has k(x) + min_j (d_j(x) - D_j) above 0; the positions
  // sorted by k to within a bucket (an eighth of the cheapest move) and the ln 2 a key can fall
  // below it; each position's moves those of the motion graph into the corridor, sorted, with
  // an earlier neighbour for every p > 0.
  Rng rng(21);
  const FeatureMap m = test::CharMap(test::BlockTerrain(40, 0.15, rng));
  const RobotModel model(m, SolverOptions{});
  const MotionGraph& g = model.graph();
  const std::vector<double> w = {-1, -2, 0.5};
  std::vector<int> start_cells;
  for (int col : {2, 20, 37}) start_cells.push_back(FreeCell(m, col, 35));
  const int goal = FreeCell(m, 25, 3);
  const auto moves = test::Moves(m, w, 2.0);
  for (double tau : {2.0, 8.0})
    for (double margin : {3.0, 30.0}) {
      std::vector<double> tw = w;
      for (double& x : tw) x *= tau;
      double kappa;
      const std::vector<double> rc = model.solver().RowCosts(tw, &kappa, tau * 2.0);
      std::vector<int> starts;
      for (int c : start_cells) starts.push_back(model.node(c));
      CorridorReport report;
      const auto order =
          MakeCorridorOrder(g, model.node(goal), starts, rc, CorridorReachFor(rc, margin), &report);
      const double alpha = 1.0 - Theta() / (tau * 2.0);
      const std::vector<double> dg = Distances(moves, tau, goal, false, -1);
      std::vector<double> slack(m.num_cells(), kInf);
      for (std::size_t j = 0; j < start_cells.size(); ++j) {
        const std::vector<double> ds = Distances(moves, tau, start_cells[j], true, goal);
        const double reach = (dg[start_cells[j]] + margin) / alpha;
        EXPECT_NEAR(report.start_cost[j], dg[start_cells[j]], 1e-9 * reach);
        EXPECT_NEAR(report.reach[j], reach, 1e-9 * reach);
        for (int c = 0; c < m.num_cells(); ++c)
          slack[c] = std::min(slack[c], ds[c] + dg[c] - reach);
      }
      // The soft keys in the order's own sequence (exact logs; the order's keys use a table of
      // log(1 + e^-x) good to 1.2e-4 per term, hence the tolerance).
      const double tol = 0.05;
      std::vector<double> key(m.num_cells(), kInf);
      key[goal] = 0.0;
      for (int p = 1; p < order->size(); ++p) {
        const int c = g.cell_of_node[order->node_of_pos[p]];
        double lowest = kInf, sum = 0.0;
        for (const test::Edge& e : moves[c])
          if (order->pos_of_node[model.node(e.to)] >= 0 && order->pos_of_node[model.node(e.to)] < p)
            lowest = std::min(lowest, tau * e.cost + key[e.to]);
        for (const test::Edge& e : moves[c])
          if (order->pos_of_node[model.node(e.to)] >= 0 && order->pos_of_node[model.node(e.to)] < p)
            sum += std::exp(lowest - tau * e.cost - key[e.to]);
        key[c] = lowest - std::log(sum);
      }
      int inside = 0, beside = 0;
      for (int c = 0; c < m.num_cells(); ++c) {
        if (m.is_obstacle(c)) continue;
        const bool in = order->pos_of_node[model.node(c)] >= 0;
        if (slack[c] < -1e-6) {
          EXPECT_TRUE(in) << "tau " << tau << " cell " << c;  // every cell of E
        }
        if (in && c != goal) {
          EXPECT_LE(key[c], dg[c] + tol) << c;
          EXPECT_LE(key[c] - dg[c] + slack[c], tol) << "tau " << tau << " cell " << c;
        }
        inside += in;
        beside += in && slack[c] > 1e-6;
      }
      EXPECT_GT(inside, 0);
      EXPECT_LT(beside, inside / 2);
      if (tau == 8.0) {
        EXPECT_LT(order->size(), g.num_nodes()) << "margin " << margin;
      }
      EXPECT_EQ(order->node_of_pos[0], model.node(goal));
      double last = 0.0;
      for (int p = 0; p < order->size(); ++p) {
        const int node = order->node_of_pos[p];
        ASSERT_EQ(order->pos_of_node[node], p);
        const double k = key[g.cell_of_node[node]];
        EXPECT_GE(k, last - tau * 2.0 / 8 - std::log(2.0) - tol) << p;
        last = std::max(last, k);
        std::set<int> expected;
        for (int e = g.offsets[node]; e < g.offsets[node + 1]; ++e)
          if (order->pos_of_node[g.targets[e]] >= 0)
            expected.insert(order->pos_of_node[g.targets[e]]);
        std::set<int> seen;
        int earlier = 0;
        for (int e = order->offsets[p]; e < order->offsets[p + 1]; ++e) {
          seen.insert(order->targets[e]);
          if (e > order->offsets[p]) {
            EXPECT_LT(order->targets[e - 1], order->targets[e]);
          }
          earlier += order->targets[e] < p;
          EXPECT_EQ(order->targets[order->Reverse(p, e)], p);
        }
        EXPECT_EQ(seen, expected);
        EXPECT_EQ(order->first_later[p], order->offsets[p] + earlier);
        if (p > 0) {
          EXPECT_GT(earlier, 0) << p;
        }
      }
    }
}

TEST(GoalOrder, PathsLeavingACorridorCarryAtMostTheBound) {
  // The theorem, for any reach D: with E = {d_s + d_g <= D} and every other cell an obstacle,
  // dense solves give 0 <= ln Z - ln Z_E <= log(1 + e^(V_E(s) - alpha D)). Reaches from 1.0001
  // d_g(s) up make the truncation visible; the same bound without the entropy's share (alpha
  // = 1) fails on some of them, so the check has teeth.
  Rng rng(4);
  const FeatureMap m = test::CharMap(test::BlockTerrain(18, 0.1, rng));
  const std::vector<double> w = {-1, -2, 0.5};
  const int start = FreeCell(m, 1, 16), goal = FreeCell(m, 16, 2);
  const auto moves = test::Moves(m, w, 2.0);
  int naive_fails = 0, visible = 0;
  for (double tau : {1.0, 2.0, 4.0}) {
    const double alpha = 1.0 - Theta() / (tau * 2.0);
    const std::vector<double> dg = Distances(moves, tau, goal, false, -1);
    const std::vector<double> ds = Distances(moves, tau, start, true, goal);
    const double full = test::DenseLogZ(m, w, 2.0, goal, tau)[start];
    for (double f : {1.0001, 1.01, 1.05, 1.2, 1.5, 2.0, 4.0}) {
      const double reach = f * dg[start];
      std::vector<char> keep(m.num_cells(), 0);
      for (int c = 0; c < m.num_cells(); ++c) keep[c] = ds[c] + dg[c] <= reach;
      const double part = test::DenseLogZ(m, w, 2.0, goal, tau, keep)[start];
      const std::string what = "tau " + std::to_string(tau) + " reach " + std::to_string(f);
      EXPECT_GE(full - part, -1e-12) << what;
      EXPECT_LE(full - part, std::log1p(std::exp(-part - alpha * reach)) + 1e-12) << what;
      naive_fails += full - part > std::log1p(std::exp(-part - reach)) + 1e-12;
      visible += full - part > 1e-6;
    }
  }
  EXPECT_GT(visible, 3);
  EXPECT_GT(naive_fails, 0);
}

TEST(GoalOrder, CorridorSolveIsWithinTheMarginOfTheWholeMap) {
  // MakeCorridorOrder's E for margins down to 0.25 nats: the dense ln Z on E is within e^-m of
  // the whole map's, and the solver on the corridor's order reaches the dense V_E(s).
  Rng rng(4);
  const FeatureMap m = test::CharMap(test::BlockTerrain(18, 0.1, rng));
  const RobotModel model(m, SolverOptions{});
  const MotionGraph& g = model.graph();
  const std::vector<double> w = {-1, -2, 0.5};
  const int start = FreeCell(m, 1, 16), goal = FreeCell(m, 16, 2);
  for (double tau : {1.0, 4.0, 8.0})
    for (double margin : {0.25, 4.0}) {
      std::vector<double> tw = w;
      for (double& x : tw) x *= tau;
      double kappa;
      const std::vector<double> rc = model.solver().RowCosts(tw, &kappa, tau * 2.0);
      const auto order = MakeCorridorOrder(g, model.node(goal), {model.node(start)}, rc,
                                           CorridorReachFor(rc, margin));
      std::vector<char> keep(m.num_cells(), 0);
      for (int node : order->node_of_pos) keep[g.cell_of_node[node]] = 1;
      const double full = test::DenseLogZ(m, w, 2.0, goal, tau)[start];
      const double part = test::DenseLogZ(m, w, 2.0, goal, tau, keep)[start];
      const std::string what = "tau " + std::to_string(tau) + " margin " + std::to_string(margin);
      EXPECT_GE(full - part, -1e-12) << what;
      EXPECT_LE(full - part, std::exp(-margin)) << what;
      if (tau == 8.0) {
        EXPECT_LT(order->size(), g.num_nodes() / 2) << what;
      }
      std::vector<TargetValues> tv;
      const std::vector<double> bases = {tau * 2.0};
      model.solver().SolveBatchAtTargets(order, {tw}, {order->pos_of_node[model.node(start)]}, &tv,
                                         &bases);
      EXPECT_NEAR(tv[0].values[0], -part, 1e-6 * std::max(1.0, part)) << what;
    }
}

TEST(GoalOrder, CorridorOfOtherCostsHoldsAVectorWithinItsReach) {
  // A vector swept in the corridor of other row costs (another tau of the same terrain, or
  // another ranking altogether) with CorridorReachFor's reach: the dense ln Z of the vector on
  // that corridor is within e^-m of the whole map's.
  Rng rng(6);
  const FeatureMap m = test::CharMap(test::BlockTerrain(18, 0.1, rng));
  const RobotModel model(m, SolverOptions{});
  const MotionGraph& g = model.graph();
  const int start = FreeCell(m, 2, 15), goal = FreeCell(m, 15, 1);
  struct Case {
    std::vector<double> w;
    double tau;
    std::vector<double> order_w;
    double order_tau;
  };
  const std::vector<Case> cases = {{{-1, -2, 0.5}, 8.0, {-1, -2, 0.5}, 4.0},
                                   {{-1, -2, 0.5}, 6.0, {0, -1, 0}, 6.0},
                                   {{0, -2, -1}, 5.0, {-1, -2, 0.5}, 3.0}};
  for (const Case& c : cases)
    for (double margin : {0.25, 3.0}) {
      double kappa;
      std::vector<double> tw = c.w, ow = c.order_w;
      for (double& x : tw) x *= c.tau;
      for (double& x : ow) x *= c.order_tau;
      const std::vector<double> cost = model.solver().RowCosts(tw, &kappa, c.tau * 2.0);
      const std::vector<double> order_cost = model.solver().RowCosts(ow, &kappa, c.order_tau * 2.0);
      const CorridorReach reach = CorridorReachFor(cost, margin, order_cost);
      EXPECT_GE(reach.stretch, CorridorStretch(cost) * (1 - 1e-12));
      const auto order =
          MakeCorridorOrder(g, model.node(goal), {model.node(start)}, order_cost, reach);
      std::vector<char> keep(m.num_cells(), 0);
      for (int node : order->node_of_pos) keep[g.cell_of_node[node]] = 1;
      const double full = test::DenseLogZ(m, c.w, 2.0, goal, c.tau)[start];
      const double part = test::DenseLogZ(m, c.w, 2.0, goal, c.tau, keep)[start];
      const std::string what = "tau " + std::to_string(c.tau) + " in the corridor of tau " +
                               std::to_string(c.order_tau) + ", margin " + std::to_string(margin);
      EXPECT_GE(full - part, -1e-12) << what;
      EXPECT_LE(full - part, std::exp(-margin)) << what;
    }
}

TEST(GoalOrder, CorridorRefusesCostsWithoutABound) {
  // The cheapest cell must cost more than theta* = 1.7627 per unit length (alpha > 0).
  Rng rng(1);
  const FeatureMap m = test::CharMap(test::BlockTerrain(16, 0.0, rng));
  const RobotModel model(m, SolverOptions{});
  double kappa;
  const std::vector<double> rc = model.solver().RowCosts({-1, -2, 0.5}, &kappa, 1.7);
  EXPECT_FALSE(std::isfinite(CorridorStretch(rc)));
  EXPECT_NE(test::ErrorOf(
                [&] { MakeCorridorOrder(model.graph(), 0, {5}, rc, CorridorReachFor(rc, 30.0)); }),
            "");
  const std::vector<double> ok = model.solver().RowCosts({-1, -2, 0.5}, &kappa, 4.0);
  EXPECT_NEAR(CorridorStretch(ok), 1.0 / (1.0 - Theta() / 4.0), 1e-9);
}

}  // namespace
}  // namespace rabrl
