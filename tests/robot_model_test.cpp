#include "rabrl/robot_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <thread>

#include "rabrl/error.h"
#include "rabrl/random.h"
#include "test_util.h"

namespace rabrl {
namespace {

const std::vector<std::string> kRows = {"..g.m.", ".##gm.", "g..g..", "mm.#..", "..g..."};

Demonstration Demo(const FeatureMap& m, std::vector<Cell> cells) {
  Demonstration d{"d", {}};
  for (Cell c : cells) d.cells.push_back(m.index(c));
  return d;
}

double LogZ(const RobotModel& model, const std::vector<double>& w, int start, int goal) {
  return -model.Solve(w, goal).ValueAtNode(model.graph().node_of_cell[start]);
}

SolverOptions Tight() {
  SolverOptions o;
  o.tolerance = 1e-11;  // finite differences divide solver error by h
  return o;
}

// (f(w + h e_k) - f(w - h e_k)) / 2h
double CentralDifference(const std::function<double(const std::vector<double>&)>& f,
                         const std::vector<double>& w, int k, double h = 1e-4) {
  auto wp = w, wm = w;
  wp[k] += h;
  wm[k] -= h;
  return (f(wp) - f(wm)) / (2 * h);
}

// count paths sampled from w = (-1, -2, 0.5) between random free cells of the model's map.
std::vector<Demonstration> SampledDemos(const RobotModel& model, std::size_t count, Rng& rng) {
  const FeatureMap& m = model.map();
  std::vector<Demonstration> demos;
  while (demos.size() < count) {
    const int goal =
        m.index(static_cast<int>(rng.below(m.width())), static_cast<int>(rng.below(m.height())));
    const int start =
        m.index(static_cast<int>(rng.below(m.width())), static_cast<int>(rng.below(m.height())));
    if (m.is_obstacle(goal) || m.is_obstacle(start) || goal == start) continue;
    const SoftValues sv = model.Solve({-1, -2, 0.5}, goal);
    if (!std::isfinite(sv.ValueAtNode(model.graph().node_of_cell[start]))) continue;
    demos.push_back(
        {std::string("d").append(std::to_string(demos.size())), model.SamplePath(sv, start, rng)});
  }
  return demos;
}

}  // namespace

TEST(RobotModel, ExpectedCountsAreTheDerivativeOfLogZ) {
  const FeatureMap m = test::CharMap(kRows);
  const RobotModel model(m, Tight());
  const std::vector<double> w = {-0.6, -1.1, 0.4};  // asphalt (k = 2) is the argmax
  const int start = m.index(0, 4), goal = m.index(5, 0);
  const SoftValues sv = model.Solve(w, goal);
  const Visitation vis = model.ExpectedVisits(sv, start);
  for (int k = 0; k < 3; ++k) {
    const double fd = CentralDifference(
        [&](const std::vector<double>& v) { return LogZ(model, v, start, goal); }, w, k);
    // d log Z / dw_k = mu_k, minus E[L] for the argmax feature (kappa moves with it).
    const double analytic = vis.expected_features[k] - (k == 2 ? vis.expected_length : 0.0);
    EXPECT_NEAR(fd, analytic, 1e-6 * std::max(1.0, std::abs(analytic))) << k;
  }
}

// Single solves in the vector's own cost order and its own soft order (SolverOptions::sweep_order
// = kCost, kSoft: the orders of `likelihood` and MaxEnt IRL): V against the dense linear solve at
// every cell, and the expected counts against the finite differences of log Z (each w +- h with
// its own order).
TEST(RobotModel, OwnCostOrderSolvesMatchTheDenseSolveAndTheDerivative) {
  for (SweepOrder order : {SweepOrder::kCost, SweepOrder::kSoft}) {
    SCOPED_TRACE(SweepOrderToString(order));
    const FeatureMap m = test::CharMap(kRows);
    SolverOptions o = Tight();
    o.sweep_order = order;
    const RobotModel model(m, o);
    const int start = m.index(0, 4), goal = m.index(5, 0);
    for (const std::vector<double>& w :
         {std::vector<double>{-0.6, -1.1, 0.4}, std::vector<double>{0.8, -0.2, -1.5}}) {
      const SoftValues sv = model.Solve(w, goal);
      EXPECT_NE(sv.order, model.Order(goal));  // its own order, not the geometric one
      const auto oracle = test::DenseLogZ(m, w, o.base_cost, goal);
      for (int c = 0; c < m.num_cells(); ++c) {
        if (m.is_obstacle(c) || !std::isfinite(oracle[c])) continue;
        EXPECT_NEAR(-sv.ValueAtNode(model.graph().node_of_cell[c]), oracle[c],
                    1e-9 * std::max(1.0, std::abs(oracle[c])))
            << c;
      }
      const Visitation vis = model.ExpectedVisits(sv, start);
      int argmax = 0;
      for (int k = 0; k < 3; ++k) argmax = w[k] > w[argmax] ? k : argmax;
      for (int k = 0; k < 3; ++k) {
        const double fd = CentralDifference(
            [&](const std::vector<double>& v) { return LogZ(model, v, start, goal); }, w, k);
        const double analytic =
            vis.expected_features[k] - (k == argmax ? vis.expected_length : 0.0);
        EXPECT_NEAR(fd, analytic, 1e-6 * std::max(1.0, std::abs(analytic))) << k;
      }
    }
  }
}

TEST(RobotModel, LogLikelihoodGradientMatchesFiniteDifferences) {
  const FeatureMap m = test::CharMap(kRows);
  const RobotModel model(m, Tight());
  const Demonstration d = Demo(m, {{0, 4}, {1, 4}, {2, 3}, {2, 2}, {3, 2}, {3, 1}, {4, 0}, {5, 0}});
  ASSERT_TRUE(IsValidPath(m, d.cells));
  for (const std::vector<double>& w :
       {std::vector<double>{-0.6, -1.1, 0.4}, std::vector<double>{0.8, -0.2, 0.1}}) {
    const DemoEvaluation ev = model.Evaluate(w, d);
    for (int k = 0; k < 3; ++k) {
      const double fd = CentralDifference(
          [&](const std::vector<double>& v) { return model.Evaluate(v, d).log_likelihood; }, w, k);
      EXPECT_NEAR(fd, ev.gradient[k], 1e-6 * std::max(1.0, std::abs(fd))) << k;
    }
    EXPECT_NEAR(ev.log_likelihood, -ev.cost - ev.log_partition, 1e-9);
    EXPECT_LT(ev.log_likelihood, 0.0);
  }
}

TEST(RobotModel, PolicySumsToOneAndFlowIsConserved) {
  const FeatureMap m = test::CharMap(kRows);
  const RobotModel model(m, SolverOptions{});
  const SoftValues sv = model.Solve({-0.6, -1.1, 0.4}, m.index(5, 0));
  const GoalOrder& o = *sv.order;
  for (int p = 1; p < o.size(); ++p) {
    double s = 0.0;
    for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) s += sv.policy(p, e);
    EXPECT_NEAR(s, 1.0, 1e-9) << p;
  }
  const int start = m.index(0, 4);
  const Visitation vis = model.ExpectedVisits(sv, start);
  EXPECT_NEAR(vis.arrival, 1.0, 1e-9);
  // D(s) = [s = start] + inflow(s) and every non-goal cell sends all of D(s) onward.
  std::vector<double> inflow(o.size(), 0.0);
  for (int p = 1; p < o.size(); ++p)
    for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e)
      inflow[o.targets[e]] += vis.visits[p] * sv.policy(p, e);
  const int sp = o.pos_of_node[model.graph().node_of_cell[start]];
  for (int p = 1; p < o.size(); ++p)
    EXPECT_NEAR(vis.visits[p], (p == sp ? 1.0 : 0.0) + inflow[p], 1e-9) << p;
  EXPECT_NEAR(inflow[0], 1.0, 1e-9);
}

TEST(RobotModel, SampledCountsAverageToExpectedCounts) {
  const FeatureMap m = test::CharMap(kRows);
  const RobotModel model(m, SolverOptions{});
  const std::vector<double> w = {-0.3, -0.8, 0.2};
  const int start = m.index(0, 4), goal = m.index(5, 0);
  const SoftValues sv = model.Solve(w, goal);
  const Visitation vis = model.ExpectedVisits(sv, start);
  Rng rng(123);
  const int n = 20000;
  std::vector<double> mean(3, 0.0), sq(3, 0.0);
  for (int i = 0; i < n; ++i) {
    const auto path = model.SamplePath(sv, start, rng);
    ASSERT_TRUE(IsValidPath(m, path));
    ASSERT_EQ(path.back(), goal);
    const auto f = model.FeatureCounts(path);
    for (int k = 0; k < 3; ++k) {
      mean[k] += f[k] / n;
      sq[k] += f[k] * f[k] / n;
    }
  }
  for (int k = 0; k < 3; ++k) {
    const double sd = std::sqrt((sq[k] - mean[k] * mean[k]) / n);
    EXPECT_NEAR(mean[k], vis.expected_features[k], 5 * sd + 1e-9) << k;
  }
  // Same seed, same path.
  Rng a(5), b(5);
  EXPECT_EQ(model.SamplePath(sv, start, a), model.SamplePath(sv, start, b));
}

TEST(RobotModel, ShiftInvarianceOnALabelMap) {
  const FeatureMap m = test::CharMap(kRows);
  const RobotModel model(m, SolverOptions{});
  const Demonstration d = Demo(m, {{0, 4}, {1, 4}, {2, 3}, {2, 2}, {3, 2}, {3, 1}, {4, 0}, {5, 0}});
  const DemoEvaluation a = model.Evaluate({-0.6, -1.1, 0.4}, d);
  const DemoEvaluation b = model.Evaluate({-0.6 + 3.7, -1.1 + 3.7, 0.4 + 3.7}, d);
  EXPECT_NEAR(a.log_likelihood, b.log_likelihood, 1e-9);
  EXPECT_NEAR(a.log_partition, b.log_partition, 1e-9);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.expected_feature_counts[k], b.expected_feature_counts[k], 1e-9);
    EXPECT_NEAR(a.gradient[k], b.gradient[k], 1e-9);
  }
}

TEST(RobotModel, FeatureWithoutCellsChangesNothing) {
  const FeatureMap m = test::CharMap({"..g...", ".##g..", "g..g..", "...#.."});  // no mud
  const RobotModel model(m, SolverOptions{});
  const Demonstration d = Demo(m, {{0, 3}, {1, 2}, {2, 2}, {3, 2}, {4, 1}, {5, 0}});
  const DemoEvaluation a = model.Evaluate({-0.6, -2.0, 0.4}, d);
  const DemoEvaluation b = model.Evaluate({-0.6, 1.0, 0.4}, d);
  EXPECT_EQ(a.log_likelihood, b.log_likelihood);
  EXPECT_EQ(a.gradient[1], 0.0);
  EXPECT_EQ(b.gradient[1], 0.0);
}

TEST(RobotModel, BatchedAndSingleSolvesAgree) {
  const FeatureMap m = test::CharMap(kRows);
  const RobotModel model(m, SolverOptions{});
  const std::vector<Demonstration> demos = {
      Demo(m, {{0, 4}, {1, 4}, {2, 3}, {2, 2}, {3, 2}, {3, 1}, {4, 0}, {5, 0}}),
      Demo(m, {{5, 4}, {4, 4}, {3, 4}, {2, 4}}),
      Demo(m, {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 0}})};
  std::vector<std::vector<double>> ws;
  for (double g : {-1.0, 0.0})
    for (double a : {-0.5, 1.0}) ws.push_back({g, -1.0, a});
  const BatchEvaluation batch = EvaluateBatch(model, ws, demos, BatchQuantity::kExpectedCounts, 2);
  for (std::size_t i = 0; i < ws.size(); ++i) {
    for (std::size_t j = 0; j < demos.size(); ++j) {
      const DemoEvaluation ev = model.Evaluate(ws[i], demos[j]);
      EXPECT_EQ(batch.log_likelihood[i][j], ev.log_likelihood);  // bit for bit
      // Alone, its flow is within the tolerance of the one swept with its goal's other drive.
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(batch.expected_features[i][j][k], ev.expected_feature_counts[k],
                    1e-10 * ev.expected_feature_counts[k]);
    }
    // Demonstrations 0 and 2 share their goal: the batch's counts are bit for bit those of the
    // goal's drives evaluated together.
    const std::vector<DemoEvaluation> together =
        model.Evaluate(model.Solve(ws[i], demos[0].goal()), {&demos[0], &demos[2]});
    EXPECT_EQ(batch.expected_features[i][0], together[0].expected_feature_counts);
    EXPECT_EQ(batch.expected_features[i][2], together[1].expected_feature_counts);
  }
}

// Many vectors whose partition functions are infinite (base cost 0.3: 4 e^-b + 4 e^-sqrt2 b > 1
// on open terrain): the error names the same vector whatever the thread count, and from run to
// run (groups are dealt by thread count; the first failing goal is solved again in order).
TEST(RobotModel, BatchErrorsNameTheSameVectorWhateverTheThreads) {
  const FeatureMap m = test::CharMap(kRows);
  SolverOptions so;
  so.base_cost = 0.3;
  const RobotModel model(m, so);
  const std::vector<Demonstration> demos = {
      Demo(m, {{0, 4}, {1, 4}, {2, 3}, {2, 2}, {3, 2}, {3, 1}, {4, 0}, {5, 0}}),
      Demo(m, {{5, 4}, {4, 4}, {3, 4}, {2, 4}})};
  std::vector<std::vector<double>> ws;
  for (double g : {-1.0, -0.5, 0.0, 0.5, 1.0})
    for (double a : {-1.0, -0.5, 0.5, 1.0}) ws.push_back({g, -1.0, a});
  std::string first;
  for (int threads : {1, 2, 3, 2, 1}) {
    const std::string e = test::ErrorOf(
        [&] { EvaluateBatch(model, ws, demos, BatchQuantity::kLogLikelihood, threads); });
    ASSERT_FALSE(e.empty()) << threads;
    if (first.empty()) first = e;
    EXPECT_EQ(e, first) << threads;
  }
}

TEST(RobotModel, LikelihoodOnlyBatchesStopAtTheStartsWithinTheTolerance) {
  // Without expected counts a batch stops once V is accurate at the demonstrations' starts.
  // Its log-likelihoods must agree with full single solves to the solver's guarantee.
  const int n = 96;
  Rng rng(8);
  std::vector<std::string> rows = test::BlockTerrain(n, 0.15, rng);
  const FeatureMap m = test::CharMap(rows);
  const RobotModel model(m, SolverOptions{});
  const std::vector<Demonstration> demos = SampledDemos(model, 4, rng);
  std::vector<std::vector<double>> ws;
  for (double g : {-2.0, -1.0, 0.0})
    for (double a : {-1.0, 1.0}) ws.push_back({g, -1.0, a});
  const BatchEvaluation batch = EvaluateBatch(model, ws, demos, BatchQuantity::kLogLikelihood, 2);
  long full_sweeps = 0;
  for (std::size_t i = 0; i < ws.size(); ++i)
    for (std::size_t j = 0; j < demos.size(); ++j) {
      const SoftValues sv = model.Solve(ws[i], demos[j].goal());
      full_sweeps += sv.summary.sweeps;
      // Within the guarantee at the start, max(1e-6, 1e-6 |V|), plus the full solve's 1e-6.
      const double v = std::abs(sv.ValueAtNode(model.node(demos[j].start())));
      EXPECT_NEAR(batch.log_likelihood[i][j], model.LogLikelihood(sv, demos[j]),
                  std::max(1e-6, 1e-6 * v) + 1e-6)
          << i << " " << j;
    }
  EXPECT_LT(batch.sweeps, full_sweeps);  // it did stop early
}

TEST(RobotModel, CorridorSolvesAgreeWithWholeMapSolves) {
  // Rationalities tau 1, 8 and 32 (weights tau w, base tau b): the vectors whose corridor's
  // stretch is within SolverOptions::corridor_stretch (tau 8, 32) are solved in their corridor
  // alone, sweeping fewer cells; their log-likelihoods agree with whole-map solves to the
  // solver's guarantee (the corridor adds at most e^-30 nats), and the bits do not depend on
  // the thread count.
  const int n = 96;
  Rng rng(12);
  const FeatureMap m = test::CharMap(test::BlockTerrain(n, 0.15, rng));
  SolverOptions with, without;
  with.sweep_order = without.sweep_order = SweepOrder::kCost;
  without.corridor_stretch = 0.0;
  const RobotModel model(m, with), whole(m, without);
  const std::vector<Demonstration> demos = SampledDemos(whole, 3, rng);
  std::vector<std::vector<double>> ws;
  std::vector<double> bases;
  for (double tau : {1.0, 8.0, 32.0})
    for (double g : {-2.0, 0.0})
      for (double a : {-1.0, 1.0}) {
        ws.push_back({tau * g, -tau, tau * a});
        bases.push_back(tau * with.base_cost);
      }
  const auto quantity = BatchQuantity::kLogLikelihood;
  const BatchEvaluation a = EvaluateBatch(model, ws, demos, quantity, 2, {}, bases);
  const BatchEvaluation b = EvaluateBatch(whole, ws, demos, quantity, 2, {}, bases);
  EXPECT_EQ(a.corridor_solves, 8 * 3);  // tau 8 and 32, toward each of the 3 goals
  EXPECT_EQ(b.corridor_solves, 0);
  EXPECT_LT(a.swept_cells, b.swept_cells);
  EXPECT_EQ(EvaluateBatch(model, ws, demos, quantity, 1, {}, bases).log_likelihood,
            a.log_likelihood);
  for (std::size_t i = 0; i < ws.size(); ++i)
    for (std::size_t j = 0; j < demos.size(); ++j) {
      const double ll = b.log_likelihood[i][j];
      EXPECT_NEAR(a.log_likelihood[i][j], ll, std::max(1e-6, 1e-9 * std::abs(ll)) + 1e-6)
          << i << " " << j;
    }
}

TEST(RobotModel, CostOrderedBatchesAgreeWithTheGeometricOrder) {
  // SweepOrder::kCost sweeps each cluster of vectors (by the ranking of their row costs) in its
  // own order, kSoft each cluster of near costs in its soft order: the fixed point is the same,
  // so the log-likelihoods agree with full single solves (geometric order) to the solver's
  // guarantee; the clusters and their orders do not depend on the thread count, so neither do
  // the bits.
  for (SweepOrder order : {SweepOrder::kCost, SweepOrder::kSoft}) {
    SCOPED_TRACE(SweepOrderToString(order));
    const int n = 80;
    Rng rng(5);
    const FeatureMap m = test::CharMap(test::BlockTerrain(n, 0.15, rng));
    SolverOptions cost;
    cost.sweep_order = order;
    const RobotModel model(m, cost), geometric(m, SolverOptions{});
    const std::vector<Demonstration> demos = SampledDemos(geometric, 3, rng);
    std::vector<std::vector<double>> ws;
    for (double g : {-2.0, -1.0, 0.0, 1.0})
      for (double md : {-2.0, 0.0, 1.0})
        for (double a : {-1.0, 1.0}) ws.push_back({g, md, a});
    // Orders built per batch and dropped give the bits of the cached ones.
    SolverOptions streamed;
    streamed.keep_goal_orders = false;
    const RobotModel dropping(m, streamed);
    const BatchEvaluation kept =
        EvaluateBatch(geometric, ws, demos, BatchQuantity::kLogLikelihood, 2);
    EXPECT_EQ(EvaluateBatch(dropping, ws, demos, BatchQuantity::kLogLikelihood, 2).log_likelihood,
              kept.log_likelihood);
    EXPECT_EQ(
        EvaluateBatch(dropping, ws, demos, BatchQuantity::kExpectedCounts, 2).expected_features,
        EvaluateBatch(geometric, ws, demos, BatchQuantity::kExpectedCounts, 2).expected_features);
    const BatchEvaluation one = EvaluateBatch(model, ws, demos, BatchQuantity::kLogLikelihood, 1);
    const BatchEvaluation two = EvaluateBatch(model, ws, demos, BatchQuantity::kLogLikelihood, 2);
    EXPECT_EQ(one.log_likelihood, two.log_likelihood);
    EXPECT_EQ(one.orders, 3 * cost.max_orders);  // 3 goals, as many clusters as allowed
    EXPECT_EQ(kept.orders, 3);
    for (std::size_t i = 0; i < ws.size(); ++i)
      for (std::size_t j = 0; j < demos.size(); ++j) {
        const SoftValues sv = geometric.Solve(ws[i], demos[j].goal());
        const double v = std::abs(sv.ValueAtNode(geometric.node(demos[j].start())));
        EXPECT_NEAR(one.log_likelihood[i][j], geometric.LogLikelihood(sv, demos[j]),
                    std::max(1e-6, 1e-6 * v) + 1e-6)
            << i << " " << j;
      }
    // Expected counts (full solves) in the cost orders: the same counts to the tolerance.
    const BatchEvaluation full = EvaluateBatch(model, ws, demos, BatchQuantity::kExpectedCounts, 2);
    for (std::size_t i = 0; i < ws.size(); i += 5)
      for (std::size_t j = 0; j < demos.size(); ++j) {
        const DemoEvaluation ev = geometric.Evaluate(ws[i], demos[j]);
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(full.expected_features[i][j][k], ev.expected_feature_counts[k],
                      1e-5 * (1 + std::abs(ev.expected_feature_counts[k])));
      }
  }
}

TEST(RobotModel, LikelihoodOnlyBatchesNameAnInvalidDemonstration) {
  // Two demonstrations toward one goal, so the batch solves at their starts: the second starts
  // in a walled-off pocket (its start is no position of the goal's order) and jumps the wall.
  // The batch must refuse it by name, as a single evaluation does.
  const FeatureMap m = test::CharMap({"...#.", "...#.", "...##", "....."});
  const RobotModel model(m, SolverOptions{});
  const Demonstration ok = Demo(m, {{2, 0}, {1, 1}, {0, 2}, {0, 3}});
  Demonstration bad = Demo(m, {{4, 1}, {2, 1}, {1, 2}, {0, 3}});
  bad.name = "jumper";
  const std::string batch = test::ErrorOf([&] {
    EvaluateBatch(model, {{-1, -1, 0}, {0, -1, 0}}, {ok, bad}, BatchQuantity::kLogLikelihood, 2);
  });
  EXPECT_NE(batch.find("'jumper' is not a valid 8-connected path"), std::string::npos) << batch;
  EXPECT_NE(test::ErrorOf([&] {
              model.Evaluate({-1, -1, 0}, bad);
            }).find("jumper"),
            std::string::npos);
}

TEST(RobotModel, EquivalentVectorsShareOneSolve) {
  // No mud on the map: vectors equal up to a shift, or differing only in mud, are one model.
  const FeatureMap m = test::CharMap({"..g...", ".##g..", "g..g..", "...#.."});
  const RobotModel model(m, SolverOptions{});
  const std::vector<Demonstration> demos = {
      Demo(m, {{0, 3}, {1, 2}, {2, 2}, {3, 2}, {4, 1}, {5, 0}}),
      Demo(m, {{5, 3}, {4, 3}, {4, 2}, {3, 2}})};
  const std::vector<std::vector<double>> ws = {{-2, -1, 0}, {-1, 0, 1}, {-2, 1, 0},
                                               {0, 0, 0},   {1, 1, 1},  {1, -2, -1}};
  const BatchEvaluation batch = EvaluateBatch(model, ws, demos, BatchQuantity::kExpectedCounts, 2);
  EXPECT_EQ(batch.distinct_vectors, 3);
  EXPECT_EQ(batch.solves, 3 * 2);
  for (std::size_t i = 0; i < ws.size(); ++i)
    for (std::size_t j = 0; j < demos.size(); ++j) {
      const DemoEvaluation ev = model.Evaluate(ws[i], demos[j]);
      EXPECT_EQ(batch.log_likelihood[i][j], ev.log_likelihood) << i << " " << j;
      EXPECT_EQ(batch.expected_features[i][j], ev.expected_feature_counts) << i << " " << j;
    }
}

// Visits within `rel` of the reference's largest, expected counts within `rel` relative.
static void ExpectFlowsAgree(const Visitation& reference, const Visitation& other, double rel) {
  double dmax = 0.0;
  for (double v : reference.visits) dmax = std::max(dmax, v);
  ASSERT_EQ(reference.visits.size(), other.visits.size());
  for (std::size_t p = 0; p < reference.visits.size(); ++p)
    EXPECT_NEAR(other.visits[p], reference.visits[p], rel * dmax) << p;
  for (std::size_t k = 0; k < reference.expected_features.size(); ++k)
    EXPECT_NEAR(other.expected_features[k], reference.expected_features[k],
                rel * std::abs(reference.expected_features[k]))
        << k;
}

// The flow equation D(p) = [p = s] + sum_t D(t) pi(t -> p) iterated over every position
// (plain Gauss-Seidel, backward, to 1e-15 of the largest D): the reference of the flows that
// keep to their corridor.
static std::vector<double> DenseFlow(const SoftValues& sv, int sp) {
  const GoalOrder& o = *sv.order;
  const int n = o.size();
  std::vector<std::vector<std::pair<int, double>>> inflow(n);  // (t, pi(t -> p))
  for (int t = 1; t < n; ++t)
    for (int e = o.offsets[t]; e < o.offsets[t + 1]; ++e)
      if (o.targets[e] != 0) inflow[o.targets[e]].push_back({t, sv.policy(t, e)});
  std::vector<double> dense(n, 0.0);
  for (int sweep = 0;; ++sweep) {
    if (sweep >= 100000) throw Error("DenseFlow did not converge");
    double change = 0.0, dmax = 0.0;
    for (int p = n - 1; p >= 1; --p) {
      double s = p == sp ? 1.0 : 0.0;
      for (const auto& [t, pi] : inflow[p]) s += dense[t] * pi;
      change = std::max(change, std::abs(s - dense[p]));
      dmax = std::max(dmax, s);
      dense[p] = s;
    }
    if (change <= 1e-15 * dmax) return dense;
  }
}

// mu from visits per position, by its definition (length-weighted features of entered cells).
static std::vector<double> CountsOf(const RobotModel& model, const SoftValues& sv,
                                    const std::vector<double>& d) {
  const GoalOrder& o = *sv.order;
  const int D = model.graph().num_features;
  std::vector<double> mu(D, 0.0);
  for (int p = 1; p < o.size(); ++p)
    for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) {
      const double flow = d[p] * sv.policy(p, e) * (o.diagonal(e) ? std::sqrt(2.0) : 1.0);
      for (int k = 0; k < D; ++k)
        mu[k] += flow * model.graph().features[o.node_of_pos[o.targets[e]] * D + k];
    }
  return mu;
}

TEST(RobotModel, RelaxedFlowMatchesPlainGaussSeidelInFewerSweeps) {
  // 128^2 blocks of terrain, a start far from the goal: the over-relaxed backward flow sweeps
  // (the default) and plain alternating Gauss-Seidel reach the same expected visits and
  // counts, the relaxed ones in fewer sweeps.
  Rng rng(5);
  std::vector<std::string> rows = test::BlockTerrain(128, 0.15, rng);
  rows[120][5] = rows[10][110] = '.';
  const FeatureMap m = test::CharMap(rows);
  SolverOptions plain;
  plain.adaptive_relaxation = false;
  const RobotModel relaxed_model(m, SolverOptions{}), plain_model(m, plain);
  const std::vector<double> w = {-1, -2, 0.5};
  const int start = m.index(5, 120), goal = m.index(110, 10);
  const SoftValues sv = relaxed_model.Solve(w, goal);
  const Visitation a = relaxed_model.ExpectedVisits(sv, start);
  const Visitation b = plain_model.ExpectedVisits(sv, start);
  EXPECT_LT(a.sweeps * 2, b.sweeps) << a.sweeps << " vs " << b.sweeps;
  ExpectFlowsAgree(b, a, 1e-9);
  EXPECT_NEAR(a.arrival, 1.0, 1e-9);
}

TEST(RobotModel, FlowKeepsToItsCorridorAndMatchesTheFullFlow) {
  // 200^2 blocks, a start far from the goal. ExpectedVisits sweeps only the positions the flow
  // reaches with at least 1e-20 visits; the reference here iterates the flow equation
  // D(p) = [p = s] + sum_t D(t) pi(t -> p) over every position (plain Gauss-Seidel, backward,
  // to 1e-15 of the largest D). Visits and counts agree, the corridor is a minority of the
  // positions, and the flow's bits do not depend on the solver's ranges or threads.
  Rng rng(7);
  std::vector<std::string> rows = test::BlockTerrain(200, 0.15, rng);
  rows[190][5] = rows[8][190] = '.';
  const FeatureMap m = test::CharMap(rows);
  const std::vector<double> w = {-1, -2, 0.5};
  const int start = m.index(5, 190), goal = m.index(190, 8);
  SolverOptions split;
  split.ranges = split.threads = 2;
  const RobotModel model(m, SolverOptions{}), model2(m, split);
  const SoftValues sv = model.Solve(w, goal);
  const GoalOrder& o = *sv.order;
  const int n = o.size(), sp = o.pos_of_node[model.graph().node_of_cell[start]];
  const std::vector<double> dense = DenseFlow(sv, sp);
  const Visitation vis = model.ExpectedVisits(sv, start);
  double dmax = 0.0;
  int reached = 0;
  for (int p = 0; p < n; ++p) {
    dmax = std::max(dmax, dense[p]);
    reached += vis.visits[p] != 0.0;
  }
  for (int p = 0; p < n; ++p) EXPECT_NEAR(vis.visits[p], dense[p], 1e-9 * dmax) << p;
  const std::vector<double> mu = CountsOf(model, sv, dense);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(vis.expected_features[k], mu[k], 1e-10 * std::abs(mu[k])) << k;
  EXPECT_LT(2 * reached, n) << reached << " of " << n << " positions reached";
  EXPECT_NEAR(vis.arrival, 1.0, 1e-9);
  const Visitation other = model2.ExpectedVisits(sv, start);
  EXPECT_EQ(vis.visits, other.visits);
  EXPECT_EQ(vis.expected_features, other.expected_features);
}

TEST(RobotModel, FlowsFromSeveralStartsSweptInLanesMatchTheFullFlows) {
  // 160^2 blocks, the goal at the centre, drives from a cluster of nearby starts left of it (one
  // start twice) and from two starts on the other sides. The cluster's flows are swept together
  // in lanes (the union of their corridors, one read of the policy for all); the others, whose
  // corridors meet the cluster's only at the goal, each alone. Every start's visits and counts
  // agree with the dense flow equation's from that start alone, a repeated start has its twin's
  // bits, and the lanes' bits do not depend on the solver's ranges.
  Rng rng(13);
  std::vector<std::string> rows = test::BlockTerrain(160, 0.15, rng);
  const FeatureMap m = test::CharMap(rows);
  auto free_cell = [&](int x, int y) {
    while (m.is_obstacle(m.index(x, y))) ++x;
    return m.index(x, y);
  };
  const int goal = free_cell(80, 80);
  std::vector<int> starts;
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{
           {6, 80}, {9, 78}, {4, 75}, {8, 84}, {6, 86}, {150, 80}, {80, 152}})
    starts.push_back(free_cell(x, y));
  starts.insert(starts.begin() + 2, starts[0]);  // the first start again
  SolverOptions split;
  split.ranges = split.threads = 2;
  const RobotModel model(m, SolverOptions{}), model2(m, split);
  const SoftValues sv = model.Solve({-1, -2, 0.5}, goal);
  const GoalOrder& o = *sv.order;
  const std::vector<Visitation> lanes = model.ExpectedVisits(sv, starts);
  ASSERT_EQ(lanes.size(), starts.size());
  for (std::size_t j = 0; j < starts.size(); ++j) {
    SCOPED_TRACE(j);
    const int sp = o.pos_of_node[model.graph().node_of_cell[starts[j]]];
    const std::vector<double> dense = DenseFlow(sv, sp);
    const double dmax = *std::max_element(dense.begin(), dense.end());
    ASSERT_EQ(lanes[j].visits.size(), dense.size());
    for (std::size_t p = 0; p < dense.size(); ++p)
      ASSERT_NEAR(lanes[j].visits[p], dense[p], 1e-9 * dmax) << p;
    const std::vector<double> mu = CountsOf(model, sv, dense);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(lanes[j].expected_features[k], mu[k], 1e-10 * std::abs(mu[k])) << k;
    EXPECT_NEAR(lanes[j].arrival, 1.0, 1e-9);
  }
  // The first start's flow is swept in lanes with at least three others of the cluster (which
  // join follows the lanes' costs: docs/model.md); the far starts' flows alone.
  EXPECT_GE(lanes[0].lanes, 4);
  for (int j : {6, 7}) EXPECT_EQ(lanes[j].lanes, 1) << j;
  EXPECT_EQ(lanes[2].visits, lanes[0].visits);
  EXPECT_EQ(lanes[2].expected_features, lanes[0].expected_features);
  const std::vector<Visitation> other = model2.ExpectedVisits(sv, starts);
  for (std::size_t j = 0; j < starts.size(); ++j) {
    EXPECT_EQ(other[j].visits, lanes[j].visits) << j;
    EXPECT_EQ(other[j].expected_features, lanes[j].expected_features) << j;
  }
  // A start from which the goal cannot be reached fails the call, naming the start.
  std::vector<std::string> walled = {".....", ".###.", ".#.#.", ".###.", "....."};
  const FeatureMap w = test::CharMap(walled);
  const RobotModel wm(w, SolverOptions{});
  const SoftValues wsv = wm.Solve({-1, -2, 0.5}, w.index(4, 4));
  const std::string error = test::ErrorOf([&] {
    wm.ExpectedVisits(wsv, std::vector<int>{w.index(0, 0), w.index(2, 2)});
  });
  EXPECT_NE(error.find("is unreachable from"), std::string::npos) << error;
  EXPECT_NE(error.find("col 2, row 2"), std::string::npos) << error;
  // Without visits: the same counts.
  const std::vector<Visitation> counts = model.ExpectedVisits(sv, starts, 1e-11, false);
  for (std::size_t j = 0; j < starts.size(); ++j) {
    EXPECT_TRUE(counts[j].visits.empty());
    EXPECT_EQ(counts[j].expected_features, lanes[j].expected_features) << j;
  }
}

TEST(RobotModel, FlowBuffersKeptPerThreadLeaveNoTrace) {
  // ExpectedVisits keeps its per-thread state (slots, frontier bits, D by activation number)
  // from one flow to the next. A small flow after a larger one on another map, and the same
  // flow again, must have the bits of that flow in a thread that has run nothing else.
  Rng rng(11);
  const FeatureMap big = test::CharMap(test::BlockTerrain(120, 0.15, rng));
  const FeatureMap small = test::CharMap(test::BlockTerrain(40, 0.1, rng));
  const std::vector<double> w = {-1, -2, 0.5};
  const RobotModel big_model(big, SolverOptions{}), model(small, SolverOptions{});
  auto free_cell = [](const FeatureMap& m, int x, int y) {
    while (m.is_obstacle(m.index(x, y))) ++x;
    return m.index(x, y);
  };
  const SoftValues big_sv = big_model.Solve(w, free_cell(big, 110, 110));
  const SoftValues sv = model.Solve(w, free_cell(small, 35, 3));
  const int start = free_cell(small, 2, 36);
  Visitation fresh;
  std::thread([&] { fresh = model.ExpectedVisits(sv, start); }).join();
  const Visitation large = big_model.ExpectedVisits(big_sv, free_cell(big, 3, 5));
  ASSERT_GT(large.visits.size(), fresh.visits.size());
  for (int round = 0; round < 2; ++round) {
    const Visitation again = model.ExpectedVisits(sv, start);
    EXPECT_EQ(again.visits, fresh.visits);
    EXPECT_EQ(again.expected_features, fresh.expected_features);
    EXPECT_EQ(again.sweeps, fresh.sweeps);
  }
}

}  // namespace rabrl

namespace rabrl {
namespace {
template <class T>
double Bytes(const std::vector<T>& v) {
  return static_cast<double>(v.size() * sizeof(T));
}

TEST(RobotModel, MemoryEstimateCountsTheArraysItNames) {
  // The persistent arrays of the map, the motion graph and a goal order, counted from the
  // objects themselves, against EstimateMemory's terms (the order's term carries one order's
  // build transient on top: 12 N + 8 E bytes).
  std::vector<std::string> rows;
  for (int r = 0; r < 40; ++r) {
    std::string row;
    for (int c = 0; c < 60; ++c) row += ".gm"[(r / 4 + c / 5) % 3];  // no obstacle: all reachable
    rows.push_back(row);
  }
  const FeatureMap map = test::CharMap(rows);
  const RobotModel model(map, SolverOptions{});
  const MotionGraph& g = model.graph();
  double map_bytes = Bytes(map.obstacle_mask()) + Bytes(map.labels());
  for (int f = 0; f < map.num_features(); ++f) map_bytes += Bytes(map.layer(f));
  const double graph_bytes = Bytes(g.cell_of_node) + Bytes(g.node_of_cell) + Bytes(g.offsets) +
                             Bytes(g.targets) + Bytes(g.diagonal) + Bytes(g.features) +
                             Bytes(g.row_of_node) + Bytes(g.distinct_rows);
  const auto o = MakeGoalOrder(g, model.node(map.index(30, 20)));
  ASSERT_EQ(o->size(), g.num_nodes());
  const double order_bytes = Bytes(o->node_of_pos) + Bytes(o->pos_of_node) + Bytes(o->offsets) +
                             Bytes(o->targets) + Bytes(o->move_kind) + Bytes(o->first_later);
  const double N = g.num_nodes(), E = g.num_edges();
  const MotionGraphSize size = MotionGraph::SizeOf(map);
  EXPECT_EQ(size.nodes, g.num_nodes());
  EXPECT_EQ(size.edges, g.num_edges());
  EXPECT_EQ(MotionGraph::SizeOf(test::CharMap(kRows)).edges,
            MotionGraph::Build(test::CharMap(kRows)).num_edges());  // obstacles, corners
  const MemoryEstimate one = EstimateMemory(map, size, 64, 1, false, true, 1);
  EXPECT_NEAR(one.map, map_bytes, 0.001 * map_bytes);
  EXPECT_NEAR(one.graph, graph_bytes, 0.01 * graph_bytes);
  EXPECT_NEAR(one.orders - (12 * N + 8 * E), order_bytes, 0.001 * order_bytes);
  // 8 lanes x (u, next u: 8 B; J, next J: 4 B); the corridors' search (13 B) and one lane
  // (u: 8 B; J: 4 B; g: 8 B per move).
  EXPECT_EQ(one.solver, 8 * 24 * N + 25 * N + 8 * E);
  EXPECT_EQ(one.values, 0.0);
  // Goals: EvaluateBatch keeps at most threads + 1 orders, MaxEnt IRL all of them.
  const MemoryEstimate batch = EstimateMemory(map, size, 64, 10, false, false, 2);
  const MemoryEstimate maxent = EstimateMemory(map, size, 1, 10, true, true, 2);
  EXPECT_NEAR(batch.orders - (12 * N + 8 * E), 3 * order_bytes, 0.003 * order_bytes);
  EXPECT_NEAR(maxent.orders - (12 * N + 8 * E), 10 * order_bytes, 0.01 * order_bytes);
  EXPECT_EQ(batch.solver, 2 * one.solver);
  EXPECT_EQ(maxent.solver, 2 * 24 * N);  // one lane
  // Full solves keep per vector V0, u, the policy's normaliser (8 N each) and the move weights
  // (8 E), and per thread the visitation's state, a corridor being at most the map: per active
  // position 8 slots (source 4 B, probability 8 B), earlier and frontier (1 B each), position
  // (4 B), reach (8 B), D per lane (8 B), the renumbering's new number and mark (4 B, 1 B); per
  // position the activation number (4 B). The jobs' flows keep no map-sized visits.
  EXPECT_EQ(maxent.values, 2 * (24 * N + 8 * E) + 2 * (8 * 12 + 1 + 1 + 4 + 8 + 8 + 4 + 1 + 4) * N);
  // Eight drives to one goal: their flows in 8 lanes, 7 more D per active position.
  const MemoryEstimate lanes = EstimateMemory(map, size, 1, 10, true, true, 2, 8);
  EXPECT_EQ(lanes.values, maxent.values + 2 * 7 * 8 * N);
  EXPECT_GT(batch.total(), one.total());
  EXPECT_NE(maxent.Report().find("goal orders"), std::string::npos);
}
}  // namespace
}  // namespace rabrl
