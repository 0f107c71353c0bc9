// Soft value iteration against first-principles oracles: a dense linear solve of z = b + M z and
// brute-force path enumeration with a bounded tail.
#include "rabrl/soft_value_iteration.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <set>

#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/random.h"
#include "rabrl/robot_model.h"
#include "test_util.h"

namespace rabrl {
namespace {

FeatureMap RandomMap(int w, int h, double obstacles, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<std::string> rows(h, std::string(w, '.'));
  for (auto& r : rows)
    for (auto& c : r) {
      const double u = rng.uniform();
      c = u < obstacles ? '#' : u < obstacles + 0.3 ? 'g' : u < obstacles + 0.45 ? 'm' : '.';
    }
  rows[0][0] = '.';
  rows[h - 1][w - 1] = '.';
  return test::CharMap(rows);
}

}  // namespace

TEST(SoftValueIteration, MatchesDenseLinearSolve) {
  const std::vector<std::vector<double>> weights = {{-1, 0, 1}, {0.5, -2, 0}, {0, 0, 0}};
  int compared = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const FeatureMap m = RandomMap(3 + seed % 4, 3 + (seed * 7) % 4, 0.2, seed);
    for (const auto& w : weights)
      for (double b : {2.0, 2.5, 3.5})
        for (auto sched :
             {SweepSchedule::kAlternating, SweepSchedule::kForward, SweepSchedule::kJacobi})
          for (bool relax : {true, false}) {
            SolverOptions o;
            o.base_cost = b;
            o.schedule = sched;
            o.adaptive_relaxation = relax;
            const RobotModel model(m, o);
            const int goal = m.num_cells() - 1;
            const auto oracle = test::DenseLogZ(m, w, b, goal);
            const SoftValues sv = model.Solve(w, goal);
            EXPECT_TRUE(sv.summary.converged);
            for (int s = 0; s < m.num_cells(); ++s) {
              if (m.is_obstacle(s)) continue;
              const double v = sv.ValueAtNode(model.graph().node_of_cell[s]);
              if (!std::isfinite(oracle[s]) || oracle[s] < -1e6) {
                EXPECT_TRUE(std::isinf(v));  // not connected to the goal
                continue;
              }
              // The stated guarantee: 1e-6 relative or 1e-4 absolute; we check 1e-5 absolute.
              EXPECT_NEAR(-v, oracle[s], 1e-5) << "seed " << seed << " cell " << s;
              ++compared;
            }
          }
  }
  EXPECT_GT(compared, 2000);
}

TEST(SoftValueIteration, MatchesBruteForcePathEnumeration) {
  // 3 x 3 with one obstacle; b = 6 makes every move cost >= 6 so the tail past K moves is tiny.
  const FeatureMap m = test::CharMap({"g.m", ".#.", "..g"});
  const std::vector<double> w = {-0.5, -1.0, 0.3};
  const double b = 6.0;
  const auto moves = test::Moves(m, w, b);
  const int start = m.index(0, 0), goal = m.index(2, 2);
  // Sum exp(-C) over all paths of at most K moves that first reach the goal at their end;
  // S_K = mass of the K-move prefixes that have not reached it.
  const int K = 7;
  double z = 0.0, open_mass = 0.0;
  std::function<void(int, int, double)> walk = [&](int s, int depth, double cost) {
    if (s == goal) {
      z += std::exp(-cost);
      return;
    }
    if (depth == K) {
      open_mass += std::exp(-cost);
      return;
    }
    for (const test::Edge& e : moves[s]) walk(e.to, depth + 1, cost + e.cost);
  };
  walk(start, 0, 0.0);
  // Every row of M sums to at most rho; z(s) <= 1 / (1 - rho) bounds what an open prefix adds.
  double rho = 0.0;
  for (int s = 0; s < m.num_cells(); ++s) {
    double r = 0.0;
    for (const test::Edge& e : moves[s]) r += std::exp(-e.cost);
    rho = std::max(rho, r);
  }
  ASSERT_LT(rho, 1.0);
  const double tail = open_mass / (1.0 - rho);
  ASSERT_LT(tail / z, 1e-5);
  SolverOptions o;
  o.base_cost = b;
  const RobotModel model(m, o);
  const double logz = -model.Solve(w, goal).ValueAtNode(model.graph().node_of_cell[start]);
  EXPECT_GE(logz, std::log(z) - 1e-9);
  EXPECT_LE(logz, std::log(z + tail) + 1e-9);
}

TEST(SoftValueIteration, LargeValuesStayAccurate) {
  // 80 x 80 with costly terrain: V reaches thousands of nats. Independent schedules agree.
  const FeatureMap m = RandomMap(80, 80, 0.15, 99);
  const std::vector<double> w = {-5, -10, 0};
  SolverOptions a, j;
  a.base_cost = j.base_cost = 8.0;
  j.schedule = SweepSchedule::kJacobi;
  const RobotModel ma(m, a), mj(m, j);
  const SoftValues va = ma.Solve(w, 0), vj = mj.Solve(w, 0);
  double vmax = 0.0;
  for (int n = 0; n < ma.graph().num_nodes(); ++n) {
    const double x = va.ValueAtNode(n), y = vj.ValueAtNode(n);
    if (std::isinf(x)) {
      EXPECT_TRUE(std::isinf(y));
      continue;
    }
    vmax = std::max(vmax, x);
    EXPECT_NEAR(x, y, std::max(1e-4, 1e-6 * std::abs(x)));
  }
  EXPECT_GT(vmax, 1000.0);
  EXPECT_LT(va.summary.sweeps * 3, vj.summary.sweeps);  // Gauss-Seidel converges much faster
}

TEST(SoftValueIteration, HugeEarlyCorrectionsDoNotFakeConvergence) {
  // Open terrain (8 x 8 blocks of grass, mud, asphalt, no obstacle) at b = 2: the path entropy
  // makes u grow by ~50 orders of magnitude in the first sweep, so early residual ratios are
  // tiny although the iterate is far from the fixed point. Every schedule must still agree with
  // plain value iteration.
  const int n = 256;
  Rng rng(42);
  std::vector<std::string> rows = test::BlockTerrain(n, 0.0, rng);
  rows[n / 2][n / 2] = '.';
  const FeatureMap m = test::CharMap(rows);
  SolverOptions a, f, j;
  f.schedule = SweepSchedule::kForward;
  j.schedule = SweepSchedule::kJacobi;
  const RobotModel ma(m, a), mf(m, f), mj(m, j);
  const int goal = m.index(n / 2, n / 2);
  const std::vector<double> w = {-1, -2, 0.5};
  const SoftValues va = ma.Solve(w, goal), vf = mf.Solve(w, goal), vj = mj.Solve(w, goal);
  EXPECT_GT(va.summary.sweeps, 10);
  for (int cell :
       {m.index(0, 0), m.index(n - 1, 0), m.index(0, n - 1), m.index(n / 2 + 9, n / 2 + 1)}) {
    const int node = ma.graph().node_of_cell[cell];
    EXPECT_NEAR(va.ValueAtNode(node), vj.ValueAtNode(node), 1e-4);
    EXPECT_NEAR(vf.ValueAtNode(node), vj.ValueAtNode(node), 1e-4);
  }
}

// A serpentine corridor: rows of '.' joined at alternating ends, about n^2 / 2 cells long.
FeatureMap Serpentine(int n) {
  std::vector<std::string> rows(n, std::string(n, '#'));
  for (int r = 0; r < n; r += 2) {
    rows[r] = std::string(n, '.');
    if (r + 1 < n) rows[r + 1][(r / 2) % 2 ? 0 : n - 1] = '.';
  }
  return test::CharMap(rows);
}

TEST(SoftValueIteration, OverRelaxationConvergesToTheSameValuesInFarFewerSweepsOnACorridor) {
  // Along a long corridor plain Gauss-Seidel removes the smooth relative error of V0 only a
  // little per sweep; the relaxed update expects it and removes it at once. Both solved to
  // 1e-10 nats must agree to 1e-8 (V reaches ~2900 nats here).
  const FeatureMap m = Serpentine(40);
  SolverOptions relaxed, plain;
  relaxed.tolerance = plain.tolerance = 1e-10;
  plain.adaptive_relaxation = false;
  const RobotModel mr(m, relaxed), mp(m, plain);
  const std::vector<double> w = {0, 0, 0};
  const SoftValues vr = mr.Solve(w, 0), vp = mp.Solve(w, 0);
  double vmax = 0.0;
  for (int n = 0; n < mr.graph().num_nodes(); ++n) {
    EXPECT_NEAR(vr.ValueAtNode(n), vp.ValueAtNode(n), 1e-8) << n;
    vmax = std::max(vmax, vr.ValueAtNode(n));
  }
  EXPECT_GT(vmax, 1000.0);
  EXPECT_EQ(vr.summary.relaxation, 1.0);
  EXPECT_EQ(vp.summary.relaxation, 0.0);
  EXPECT_LT(vr.summary.sweeps * 5, vp.summary.sweeps)
      << vr.summary.sweeps << " vs " << vp.summary.sweeps;
}

TEST(SoftValueIteration, AStalledRelaxationIsCutAndStillConverges) {
  // drywatergulch (Warcraft III terrain) with this goal and these weights: the relaxed sweep
  // meets a mode that flips sign each sweep and holds the residual near 1e-6; the solver cuts
  // the lane's relaxation and converges. Against plain Gauss-Seidel at every cell, and a batch
  // holding that lane equals its single solve bit for bit.
  const FeatureMap m = io::ReadMap(std::string(RABRL_DATA_DIR) + "/movingai/wc3/drywatergulch.map");
  SolverOptions relaxed, plain;
  plain.adaptive_relaxation = false;
  const RobotModel mr(m, relaxed), mp(m, plain);
  const std::vector<double> w = {-1, 0, -2};
  const int goal = m.index(326, 473);
  const auto order = mr.Order(goal);
  SoftValues vr, vp;
  mr.solver().Solve(order, w, &vr);
  mp.solver().Solve(mp.Order(goal), w, &vp);
  EXPECT_LT(vr.summary.relaxation, 1.0);
  EXPECT_TRUE(vr.summary.converged);
  for (int n = 0; n < mr.graph().num_nodes(); ++n)
    EXPECT_NEAR(vr.ValueAtNode(n), vp.ValueAtNode(n), 2e-6) << n;
  std::vector<SoftValues> batch;
  mr.solver().SolveBatch(order, {{0, -1, -2}, w}, &batch);
  EXPECT_EQ(batch[1].summary.sweeps, vr.summary.sweeps);
  EXPECT_EQ(batch[1].summary.relaxation, vr.summary.relaxation);
  EXPECT_EQ(batch[1].scale, vr.scale);
  EXPECT_EQ(batch[1].reference, vr.reference);
}

TEST(SoftValueIteration, DivergenceIsReportedWithTheWeights) {
  const FeatureMap m = test::CharMap(std::vector<std::string>(256, std::string(256, '.')));
  SolverOptions o;
  o.base_cost = 0.05;  // row sums of M near 7.7: Z is infinite
  const RobotModel model(m, o);
  try {
    model.Solve({0, 0, 0}, 0);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("diverged"), std::string::npos) << msg;
    EXPECT_NE(msg.find("asphalt=0"), std::string::npos) << msg;
  }
}

TEST(SoftValueIteration, DivergenceOnlyWhereZIsInfinite) {
  // An open 8 x 8 map of one terrain, every move costing b per unit length. M's spectral radius
  // is below the grid's 4 e^-b cos(pi/9) + 4 e^-(sqrt2 b) cos^2(pi/9) (the absorbing goal only
  // lowers it): 0.983 at b = 1.72, where the row-sum bound (1.07) proves nothing, and 1.26 at
  // b = 1.5, where Z is infinite.
  const FeatureMap m = test::CharMap(std::vector<std::string>(8, std::string(8, '.')));
  const int goal = m.index(3, 4);
  {
    SolverOptions o;
    o.base_cost = 1.72;
    const RobotModel model(m, o);
    const SoftValues sv = model.Solve({0, 0, 0}, goal);
    EXPECT_GE(sv.summary.row_sum_bound, 1.0);
    const auto exact = test::DenseLogZ(m, {0, 0, 0}, 1.72, goal);
    for (int i = 0; i < m.num_cells(); ++i)
      EXPECT_NEAR(-sv.ValueAtNode(model.graph().node_of_cell[i]), exact[i],
                  1e-4 * std::max(1.0, std::abs(exact[i])))
          << i;
  }
  SolverOptions o;
  o.base_cost = 1.5;
  const RobotModel model(m, o);
  EXPECT_NE(test::ErrorOf([&] {
              model.Solve({0, 0, 0}, goal);
            }).find("diverged"),
            std::string::npos);
}

TEST(SoftValueIteration, NoDivergenceReportedWhenTheRowSumBoundHolds) {
  // Costly terrain with cheap pockets (road 1, grass -3, gravel -6, mud 0 on a block map, b = 2):
  // every move costs at least b, the row-sum bound is 0.78 < 1 and Z is finite, so whatever
  // the relaxed sweep does the solve must converge and agree with the dense solve.
  Rng rng(11);
  for (int trial = 0; trial < 4; ++trial) {
    const FeatureMap m = test::CharMap(test::BlockTerrain(40, 0.1, rng));
    const RobotModel model(m, SolverOptions{});
    int goal = 0;
    while (m.is_obstacle(goal)) ++goal;
    for (const std::vector<double>& w :
         {std::vector<double>{-3, 0, 1}, std::vector<double>{-6, -3, 1}, {-5, 0, 1}}) {
      SoftValues sv;
      ASSERT_EQ(test::ErrorOf([&] { sv = model.Solve(w, goal); }), "");
      EXPECT_LT(sv.summary.row_sum_bound, 1.0);
      const auto exact = test::DenseLogZ(m, w, 2.0, goal);
      for (int i = 0; i < m.num_cells(); i += 37)
        if (std::isfinite(exact[i]) && !m.is_obstacle(i)) {
          EXPECT_NEAR(-sv.ValueAtNode(model.graph().node_of_cell[i]), exact[i],
                      1e-4 * std::max(1.0, std::abs(exact[i])));
        }
    }
  }
}

TEST(SoftValueIteration, BatchedSolvesEqualSingleSolvesBitForBit) {
  // 11 vectors: one full batch of lanes and a partial one. The vectors converge after different
  // numbers of sweeps, so lanes freeze at different times; each lane must still be exactly its
  // own single solve.
  const FeatureMap m = RandomMap(60, 50, 0.15, 7);
  std::vector<std::vector<double>> ws = {{-5, -10, 0}, {0, 0, 0}, {1, -1, 0.5}};
  Rng rng(3);
  while (ws.size() < 8)
    ws.push_back({-2 + 3 * rng.uniform(), -2 + 3 * rng.uniform(), -2 + 3 * rng.uniform()});
  // The refilled lanes' vectors have wide spreads, so that their u passes variant 4's re-base
  // threshold whatever the order of equidistant cells.
  ws.push_back({-6, -12, 0});
  ws.push_back({-4, -9, 1});
  ws.push_back({0.5, -8, -3});
  // 11 vectors in 8 lanes: in the forward and Jacobi schedules lanes take vectors 8-10 as they
  // free up, in the alternating one only when all 8 are done. Variant 4 re-bases often, in
  // refilled lanes too.
  for (int variant = 0; variant < 5; ++variant) {
    const SweepSchedule schedule = variant == 1   ? SweepSchedule::kAlternating
                                   : variant == 2 ? SweepSchedule::kJacobi
                                                  : SweepSchedule::kForward;
    SolverOptions o;
    o.schedule = schedule;
    o.adaptive_relaxation = variant != 3;  // 3: plain Gauss-Seidel
    if (variant == 4) o.rebase_threshold = 1e3;
    const RobotModel model(m, o);
    const auto order = model.Order(m.index(30, 20));
    std::vector<SoftValues> batch;
    model.solver().SolveBatch(order, ws, &batch);
    ASSERT_EQ(batch.size(), ws.size());
    std::set<int> sweep_counts;
    for (std::size_t i = 0; i < ws.size(); ++i) {
      SoftValues single;
      model.solver().Solve(order, ws[i], &single);
      EXPECT_EQ(batch[i].weights, ws[i]);
      EXPECT_EQ(batch[i].kappa, single.kappa);
      EXPECT_EQ(batch[i].summary.sweeps, single.summary.sweeps);
      EXPECT_EQ(batch[i].reference, single.reference) << i;
      EXPECT_EQ(batch[i].scale, single.scale) << i;
      EXPECT_EQ(batch[i].edge_weight, single.edge_weight) << i;
      EXPECT_EQ(batch[i].policy_norm, single.policy_norm) << i;
      EXPECT_EQ(batch[i].summary.rebases, single.summary.rebases) << i;
      if (variant == 4 && i >= 8) {
        EXPECT_GT(single.summary.rebases, 0) << i;
      }
      sweep_counts.insert(single.summary.sweeps);
    }
    EXPECT_GT(sweep_counts.size(), 2u) << SweepScheduleToString(schedule);
  }
}

TEST(SoftValueIteration, ABatchLaneThatRebasesEqualsItsSingleSolve) {
  // A low re-base threshold that one lane's u passes (several times) and the other's never does:
  // the lanes re-base at different sweeps and must still match their single solves.
  const FeatureMap m = RandomMap(40, 40, 0.1, 5);
  SolverOptions o;
  o.rebase_threshold = 1e6;
  const RobotModel model(m, o);
  const auto order = model.Order(0);
  const std::vector<std::vector<double>> ws = {{0, 0, 0}, {-6, -12, 0}};
  std::vector<SoftValues> batch;
  model.solver().SolveBatch(order, ws, &batch);
  int rebased = 0;
  for (std::size_t i = 0; i < ws.size(); ++i) {
    SoftValues single;
    model.solver().Solve(order, ws[i], &single);
    EXPECT_EQ(batch[i].summary.rebases, single.summary.rebases);
    EXPECT_EQ(batch[i].scale, single.scale) << i;
    EXPECT_EQ(batch[i].reference, single.reference) << i;
    rebased += single.summary.rebases > 0;
  }
  EXPECT_EQ(rebased, 1);
}

TEST(SoftValueIteration, TargetCellSolvesStopEarlyAndMeetTheTolerance) {
  // 8 x 8 blocks of grass, mud and asphalt with 15% obstacles: cheap pockets converge slowly,
  // so a solve asked for a few cells stops well before the map-wide rule. At those cells V must
  // still be within max(1e-6, 1e-6 |V|) nats of a solve converged to 1e-12.
  const int n = 128;
  Rng rng(21);
  std::vector<std::string> rows = test::BlockTerrain(n, 0.15, rng);
  rows[100][20] = '.';
  const FeatureMap m = test::CharMap(rows);
  SolverOptions tight;
  tight.tolerance = 1e-12;
  const RobotModel model(m, SolverOptions{}), reference(m, tight);
  const auto order = model.Order(m.index(20, 100));
  std::vector<int> targets;
  while (targets.size() < 6) {
    const int cell = m.index(static_cast<int>(rng.below(n)), static_cast<int>(rng.below(n)));
    if (m.is_obstacle(cell)) continue;
    const int p = order->pos_of_node[model.graph().node_of_cell[cell]];
    if (p > 0) targets.push_back(p);
  }
  const std::vector<std::vector<double>> ws = {{-1, -2, 0.5}, {0, -2, -1}, {1, -1, 0}};
  std::vector<SoftValues> batch;
  model.solver().SolveBatch(order, ws, &batch, &targets);
  for (std::size_t i = 0; i < ws.size(); ++i) {
    SoftValues full, at_targets, exact;
    model.solver().Solve(order, ws[i], &full);
    model.solver().Solve(order, ws[i], &at_targets, &targets);
    reference.solver().Solve(order, ws[i], &exact);
    EXPECT_FALSE(full.summary.targets_only);
    EXPECT_TRUE(at_targets.summary.targets_only) << i;
    EXPECT_LT(at_targets.summary.sweeps, full.summary.sweeps) << i;
    EXPECT_EQ(batch[i].scale, at_targets.scale) << i;  // lanes: bit for bit
    EXPECT_TRUE(at_targets.edge_weight.empty());       // V only: no policy
    EXPECT_NE(test::ErrorOf([&] {
                model.ExpectedVisits(at_targets, m.index(20, 100));
              }).find("full solve"),
              std::string::npos);
    Rng sampler(1);
    EXPECT_NE(test::ErrorOf([&] {
                model.SamplePath(at_targets, m.index(20, 100), sampler);
              }).find("full solve"),
              std::string::npos);
    for (int p : targets) {
      // The guarantee: max(tolerance, relative_tolerance |V|); the rule keeps a 10x margin.
      const double tol = std::max(model.options().tolerance,
                                  model.options().relative_tolerance * std::abs(exact.value(p)));
      EXPECT_LE(at_targets.summary.target_error_bound, 0.1 * tol);
      EXPECT_NEAR(at_targets.value(p), exact.value(p), tol) << i << " " << p;
    }
  }
}

TEST(SoftValueIteration, ThreadedSolvesMeetTheToleranceAndAreDeterministic) {
  // 220 x 220 with 15% obstacles (~41,000 free cells: two ranges of positions). Each thread
  // sweeps its range in place and reads the other from the start of the sweep: every schedule
  // must still agree with a tight single-thread solve, and repeat bit for bit.
  const FeatureMap m = RandomMap(220, 220, 0.15, 4);
  SolverOptions tight;
  tight.tolerance = 1e-12;
  const RobotModel reference(m, tight);
  const std::vector<double> w = {-1, -2, 0.5};
  const int goal = m.index(0, 0);  // free in RandomMap
  const SoftValues exact = reference.Solve(w, goal);
  for (auto schedule :
       {SweepSchedule::kForward, SweepSchedule::kAlternating, SweepSchedule::kJacobi}) {
    SolverOptions o;
    o.schedule = schedule;
    o.threads = 2;
    const RobotModel model(m, o);
    const SoftValues a = model.Solve(w, goal), b = model.Solve(w, goal);
    EXPECT_EQ(a.scale, b.scale) << SweepScheduleToString(schedule);
    double worst = 0.0;
    for (int p = 0; p < a.order->size(); ++p)
      worst = std::max(worst, std::abs(a.value(p) - exact.value(p)));
    EXPECT_LT(worst, 1e-5) << SweepScheduleToString(schedule);
    std::vector<SoftValues> batch;
    model.solver().SolveBatch(a.order, {w, {0, -2, -1}}, &batch);
    EXPECT_EQ(batch[0].scale, a.scale) << SweepScheduleToString(schedule);
    // Inside an outer parallel region OpenMP gives the solve one thread: same ranges, same bits.
    SoftValues nested;
#pragma omp parallel num_threads(2)
    {
#pragma omp single
      nested = model.Solve(w, goal);
    }
    EXPECT_EQ(nested.scale, a.scale) << SweepScheduleToString(schedule);
    // The bits are the ranges', not the threads': two ranges on one thread.
    SolverOptions ranged = o;
    ranged.threads = 1;
    ranged.ranges = 2;
    EXPECT_EQ(RobotModel(m, ranged).Solve(w, goal).scale, a.scale)
        << SweepScheduleToString(schedule);
    // The split really ran: Gauss-Seidel reads other ranges one sweep late, so its bits differ
    // from one thread's; Jacobi reads only the previous sweep anyway, so its bits do not.
    o.threads = 1;
    const SoftValues one = RobotModel(m, o).Solve(w, goal);
    if (schedule == SweepSchedule::kJacobi)
      EXPECT_EQ(one.scale, a.scale);
    else
      EXPECT_NE(one.scale, a.scale);
  }
  SolverOptions bad;
  bad.threads = 0;
  std::string err;
  EXPECT_FALSE(bad.Validate(&err));
}

TEST(SoftValueIteration, DivergentLaneOfABatchIsReportedWithItsWeights) {
  const FeatureMap m = test::CharMap(std::vector<std::string>(64, std::string(64, '.')));
  SolverOptions o;
  o.base_cost = 0.05;
  const RobotModel model(m, o);
  try {
    std::vector<SoftValues> out;
    model.solver().SolveBatch(model.Order(0), {{0, 0, 0}, {0, 0, 1}}, &out);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("diverged"), std::string::npos) << e.what();
  }
}

TEST(SoftValueIteration, OptionsValidate) {
  SolverOptions o;
  std::string err;
  EXPECT_TRUE(o.Validate(&err));
  o.base_cost = 0;
  EXPECT_FALSE(o.Validate(&err));
  EXPECT_FALSE(err.empty());
  for (auto bad : std::vector<std::function<void(SolverOptions&)>>{
           [](SolverOptions& x) { x.tolerance = 0; },
           [](SolverOptions& x) { x.relative_tolerance = -1e-6; },
           [](SolverOptions& x) { x.relative_tolerance = NAN; },
           [](SolverOptions& x) { x.max_sweeps = 0; },
           [](SolverOptions& x) { x.rebase_threshold = 10; },
           [](SolverOptions& x) { x.threads = 0; }, [](SolverOptions& x) { x.ranges = -1; },
           [](SolverOptions& x) { x.max_orders = 0; }, [](SolverOptions& x) { x.max_orders = 65; },
           [](SolverOptions& x) { x.corridor_stretch = 0.5; }}) {
    SolverOptions x;
    bad(x);
    err.clear();
    EXPECT_FALSE(x.Validate(&err));
    EXPECT_FALSE(err.empty());
  }
  SweepSchedule s;
  EXPECT_TRUE(StringToSweepSchedule("jacobi", &s));
  EXPECT_EQ(s, SweepSchedule::kJacobi);
  EXPECT_STREQ(SweepScheduleToString(s), "jacobi");
  EXPECT_FALSE(StringToSweepSchedule("nope", &s));
  // Sweep orders round-trip through their names; "auto" is soft for MaxEnt IRL, cost else.
  for (SweepOrder order : {SweepOrder::kGeometric, SweepOrder::kCost, SweepOrder::kSoft}) {
    SweepOrder back = SweepOrder::kGeometric;
    EXPECT_TRUE(StringToSweepOrder(SweepOrderToString(order), &back));
    EXPECT_EQ(back, order);
    EXPECT_TRUE(StringToSweepOrder(SweepOrderToString(order), true, &back));
    EXPECT_EQ(back, order);
  }
  SweepOrder o2 = SweepOrder::kGeometric;
  EXPECT_TRUE(StringToSweepOrder("auto", true, &o2));
  EXPECT_EQ(o2, SweepOrder::kSoft);
  EXPECT_TRUE(StringToSweepOrder("auto", false, &o2));
  EXPECT_EQ(o2, SweepOrder::kCost);
  EXPECT_FALSE(StringToSweepOrder("auto", &o2));  // only `learn`'s names know it
  EXPECT_FALSE(StringToSweepOrder("nope", false, &o2));
}

TEST(SoftValueIteration, ANonFiniteWeightIsRefusedNotSolved) {
  // A NaN or infinite weight would give NaN costs: the solve must say so, in a batch and alone.
  const FeatureMap m = RandomMap(20, 20, 0.1, 5);
  const RobotModel model(m, SolverOptions{});
  const auto order = model.Order(0);
  for (double bad : {std::nan(""), HUGE_VAL}) {
    try {
      std::vector<SoftValues> out;
      model.solver().SolveBatch(order, {{0, -1, 0}, {0, bad, 0}}, &out);
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("mud="), std::string::npos) << e.what();
    }
    SoftValues sv;
    EXPECT_THROW(model.solver().Solve(order, {bad, 0, 0}, &sv), Error);
  }
}

TEST(SoftValueIteration, GoalOrderIsADistanceOrderWithSortedMovesAndTheirReverses) {
  // Against the motion graph: every move of a node appears once at its position, sorted by
  // target position, first_later splits earlier from later targets, Reverse(p, e) is the
  // move back, and the kind names the target's feature row and the move's length.
  const FeatureMap m = RandomMap(37, 23, 0.2, 11);
  const RobotModel model(m, SolverOptions{});
  const MotionGraph& g = model.graph();
  const auto order = model.Order(m.index(0, 0));
  const GoalOrder& o = *order;
  ASSERT_EQ(o.node_of_pos[0], o.goal_node);
  for (int p = 0; p < o.size(); ++p) {
    const int node = o.node_of_pos[p];
    ASSERT_EQ(o.pos_of_node[node], p);
    std::set<int> expected, seen;
    for (int e = g.offsets[node]; e < g.offsets[node + 1]; ++e)
      expected.insert(o.pos_of_node[g.targets[e]]);
    int earlier = 0;
    for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) {
      const int t = o.targets[e];
      seen.insert(t);
      if (e > o.offsets[p]) {
        EXPECT_LT(o.targets[e - 1], t);
      }
      earlier += t < p;
      const int r = o.Reverse(p, e);
      ASSERT_GE(r, o.offsets[t]);
      ASSERT_LT(r, o.offsets[t + 1]);
      EXPECT_EQ(o.targets[r], p);
      EXPECT_EQ(o.Reverse(t, r), e);
      const Cell a = m.cell(g.cell_of_node[node]), c = m.cell(g.cell_of_node[o.node_of_pos[t]]);
      const int diagonal = a.col != c.col && a.row != c.row;
      EXPECT_EQ(o.diagonal(e), diagonal != 0);
      EXPECT_EQ(o.move_kind[e], 2 * g.row_of_node[o.node_of_pos[t]] + diagonal);
    }
    EXPECT_EQ(seen, expected) << p;
    EXPECT_EQ(o.first_later[p], o.offsets[p] + earlier);
    if (p > 0) {
      EXPECT_GT(earlier, 0) << p;  // its Dijkstra parent
    }
  }
  // The rows: row_of_node names a distinct row equal to the node's features.
  const int D = g.num_features;
  for (int node = 0; node < g.num_nodes(); ++node)
    for (int k = 0; k < D; ++k)
      EXPECT_EQ(g.distinct_rows[static_cast<std::size_t>(g.row_of_node[node]) * D + k],
                g.features[static_cast<std::size_t>(node) * D + k]);
}

TEST(SoftValueIteration, ValuesAtTargetsEqualTheBatchSolvesBitForBit) {
  // 19 vectors: lanes refill twice. V at the targets, kappa and the summary must be what
  // SolveBatch (and so Solve) gives for the same targets.
  const FeatureMap m = RandomMap(60, 50, 0.15, 8);
  const RobotModel model(m, SolverOptions{});
  const auto order = model.Order(0);
  std::vector<std::vector<double>> ws;
  Rng rng(4);
  while (ws.size() < 19)
    ws.push_back({-2 + 3 * rng.uniform(), -2 + 3 * rng.uniform(), -2 + 3 * rng.uniform()});
  std::vector<int> targets = {order->size() - 1, order->size() / 2, 7, order->size() / 2};
  std::vector<SoftValues> batch;
  std::vector<TargetValues> at;
  model.solver().SolveBatch(order, ws, &batch, &targets);
  model.solver().SolveBatchAtTargets(order, ws, targets, &at);
  ASSERT_EQ(at.size(), ws.size());
  for (std::size_t i = 0; i < ws.size(); ++i) {
    EXPECT_EQ(at[i].weights, ws[i]);
    EXPECT_EQ(at[i].kappa, batch[i].kappa);
    EXPECT_EQ(at[i].summary.sweeps, batch[i].summary.sweeps);
    EXPECT_EQ(at[i].summary.targets_only, batch[i].summary.targets_only);
    ASSERT_EQ(at[i].values.size(), targets.size());
    for (std::size_t k = 0; k < targets.size(); ++k)
      EXPECT_EQ(at[i].values[k], batch[i].value(targets[k])) << i << " " << k;
  }
  // One vector alone takes the 1-lane path: the same bits.
  std::vector<TargetValues> one;
  model.solver().SolveBatchAtTargets(order, {ws[5]}, targets, &one);
  EXPECT_EQ(one[0].values, at[5].values);
}

// MonotoneValuesAtTargets: V0, the soft value over the paths that approach the goal
// monotonically in the order, against its recursion written here over test::Moves, position by
// position (V0(p) = -log sum over moves to earlier positions t of exp(-c - V0(t))); and V0 >= V,
// V from the dense solve (the bound the posterior's pruning rests on). 11 vectors: two lane
// batches, the second part full.
TEST(SoftValueIteration, MonotoneValuesMatchTheirRecursionAndBoundV) {
  const FeatureMap m = RandomMap(12, 10, 0.15, 3);
  const double b = 2.0;
  SolverOptions o;
  o.base_cost = b;
  const RobotModel model(m, o);
  const MotionGraph& g = model.graph();
  const int goal = m.num_cells() - 1;
  const auto order = model.Order(goal);
  std::vector<std::vector<double>> ws;
  Rng rng(6);
  while (ws.size() < 11)
    ws.push_back({-2 + 3 * rng.uniform(), -2 + 3 * rng.uniform(), -2 + 3 * rng.uniform()});
  std::vector<int> targets;
  for (int p = 1; p < order->size(); p += 3) targets.push_back(p);
  std::vector<TargetValues> v0;
  model.solver().MonotoneValuesAtTargets(order, ws, targets, &v0);
  ASSERT_EQ(v0.size(), ws.size());
  auto pos_of_cell = [&](int c) { return order->pos_of_node[g.node_of_cell[c]]; };
  int compared = 0;
  for (std::size_t i = 0; i < ws.size(); ++i) {
    EXPECT_EQ(v0[i].summary.sweeps, 0);
    const auto moves = test::Moves(m, ws[i], b);
    std::vector<double> rec(order->size(), 0.0);
    for (int p = 1; p < order->size(); ++p) {
      const int cell = g.cell_of_node[order->node_of_pos[p]];
      double top = -INFINITY;
      std::vector<double> terms;
      for (const test::Edge& e : moves[cell]) {
        const int t = pos_of_cell(e.to);
        if (t < 0 || t >= p) continue;
        terms.push_back(-e.cost - rec[t]);
        top = std::max(top, terms.back());
      }
      ASSERT_FALSE(terms.empty()) << "position " << p << " has no earlier neighbour";
      double sum = 0.0;
      for (double x : terms) sum += std::exp(x - top);
      rec[p] = -(top + std::log(sum));
    }
    const auto log_z = test::DenseLogZ(m, ws[i], b, goal);
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const int p = targets[k];
      EXPECT_NEAR(v0[i].values[k], rec[p], 1e-12 * (1 + std::abs(rec[p]))) << i << " " << p;
      const double v = -log_z[g.cell_of_node[order->node_of_pos[p]]];
      EXPECT_GE(v0[i].values[k], v - 1e-9) << i << " " << p;
      ++compared;
    }
  }
  EXPECT_GT(compared, 250);
  // One vector alone takes the 1-lane path: the same bits.
  std::vector<TargetValues> one;
  model.solver().MonotoneValuesAtTargets(order, {ws[9]}, targets, &one);
  EXPECT_EQ(one[0].values, v0[9].values);
}

TEST(SoftValueIteration, VeryCostlyTerrainSolvesOrIsRefusedWithAClearError) {
  // Mud at 1e4 nats per cell is never entered on this map: V must match the dense solve (where
  // e^-1e4 is 0). At 1e6 the V0 pass leaves cells far above V (their monotone paths cross
  // mud), more than the solver's reference can follow: refused, naming w and the cost, not
  // called divergence. A cost-to-go beyond 1.8e8 nats (a pocket inside three rings of mud at
  // 1e8) is refused as out of range.
  const FeatureMap m = RandomMap(30, 30, 0.1, 6);
  const RobotModel model(m, SolverOptions{});
  const auto order = model.Order(0);
  const std::vector<double> costly = {0, -1e4, 0};
  SoftValues sv;
  model.solver().Solve(order, costly, &sv);
  const std::vector<double> log_z = test::DenseLogZ(m, costly, model.options().base_cost, 0);
  int compared = 0;
  for (int cell = 0; cell < m.num_cells(); ++cell) {
    if (m.is_obstacle(cell) || !std::isfinite(log_z[cell])) continue;
    const int node = model.graph().node_of_cell[cell];
    EXPECT_NEAR(-sv.ValueAtNode(node), log_z[cell], 1e-5) << cell;
    ++compared;
  }
  EXPECT_GT(compared, 700);
  const std::string stalled = test::ErrorOf([&] {
    SoftValues out;
    model.solver().Solve(order, {0, -1e6, 0}, &out);
  });
  EXPECT_NE(stalled.find("mud=-1e+06"), std::string::npos) << stalled;
  EXPECT_NE(stalled.find("a move costs up to"), std::string::npos) << stalled;
  EXPECT_EQ(stalled.find("base-cost"), std::string::npos) << stalled;

  std::vector<std::string> rows(9, std::string(9, '.'));
  for (int r = 1; r < 8; ++r)
    for (int c = 1; c < 8; ++c) rows[r][c] = 'm';
  rows[4][4] = '.';
  const FeatureMap pocket = test::CharMap(rows);
  const RobotModel pm(pocket, SolverOptions{});
  for (int batch = 0; batch < 2; ++batch) {
    const std::string range = test::ErrorOf([&] {
      std::vector<SoftValues> out;
      std::vector<std::vector<double>> ws = {{0, -1e8, 0}};
      if (batch) ws.push_back({0, -1, 0});
      pm.solver().SolveBatch(pm.Order(0), ws, &out);
    });
    EXPECT_NE(range.find("leaves the solver's range"), std::string::npos) << range;
    EXPECT_NE(range.find("mud=-1e+08"), std::string::npos) << range;
  }
}

}  // namespace rabrl

namespace rabrl {
namespace {
// A 30 x 20 random map, its model, and one cost per distinct feature row (1, 3.5, 6, ...).
struct RowCostCase {
  FeatureMap m = RandomMap(30, 20, 0.2, 4);
  RobotModel model{m, SolverOptions{}};
  std::vector<double> cost = [this] {
    const MotionGraph& g = model.graph();
    std::vector<double> c(g.distinct_rows.size() / g.num_features);
    for (std::size_t r = 0; r < c.size(); ++r) c[r] = 1.0 + 2.5 * static_cast<double>(r);
    return c;
  }();
};

TEST(SoftValueIteration, CostOrdersPutEachCellAfterItsCheapestWay) {
  // A cost order (MakeGoalOrder with row costs) is by cost-to-go to within the cheapest move:
  // against a Dijkstra on the same costs (brute force over the small graph, in doubles), every
  // position is no more than delta = min cost behind one of its predecessors in distance, every
  // position > 0 has an earlier neighbour, and the geometric order is the unit-cost one.
  const RowCostCase rc;
  const FeatureMap& m = rc.m;
  const RobotModel& model = rc.model;
  const MotionGraph& g = model.graph();
  const std::vector<double>& cost = rc.cost;
  const int goal = model.node(m.index(0, 0));
  const auto o = MakeGoalOrder(g, goal, cost);
  // Bellman-Ford to a fixed point: dist(n) = min over moves n -> t of len c(t) + dist(t).
  std::vector<double> dist(g.num_nodes(), 1e300);
  dist[goal] = 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int n = 0; n < g.num_nodes(); ++n)
      for (int e = g.offsets[n]; e < g.offsets[n + 1]; ++e) {
        const int t = g.targets[e];
        const double d = dist[t] + (g.diagonal[e] ? std::sqrt(2.0) : 1.0) * cost[g.row_of_node[t]];
        if (d < dist[n] - 1e-12) {
          dist[n] = d;
          changed = true;
        }
      }
  }
  double running_max = 0.0;
  for (int p = 0; p < o->size(); ++p) {
    const double d = dist[o->node_of_pos[p]];
    EXPECT_GE(d, running_max - 1.0 - 1e-9) << p;  // delta = the cheapest cost, 1
    running_max = std::max(running_max, d);
    if (p > 0) {
      EXPECT_GT(o->first_later[p], o->offsets[p]) << p;  // an earlier neighbour
    }
  }
  EXPECT_EQ(MakeGoalOrder(g, goal, std::vector<double>(cost.size(), 3.0))->node_of_pos,
            MakeGoalOrder(g, goal)->node_of_pos);
  // Bad row costs are refused.
  EXPECT_NE(test::ErrorOf([&] { MakeGoalOrder(g, goal, {1.0}); }).find("one cost per"),
            std::string::npos);
  std::vector<double> bad = cost;
  bad[0] = 0.0;
  EXPECT_NE(test::ErrorOf([&] { MakeGoalOrder(g, goal, bad); }).find("> 0"), std::string::npos);
  bad[0] = 1e-9;
  EXPECT_NE(test::ErrorOf([&] { MakeGoalOrder(g, goal, bad); }).find("2^24"), std::string::npos);
}

TEST(SoftValueIteration, ARecycledGoalOrderEqualsAFreshOne) {
  // MakeGoalOrder(..., recycle): built in the buffers of an order no one else holds, every
  // array equals a fresh build's (nothing of the old order is left over), and the old object is
  // the one reused; an order that is still shared is left as it was.
  const RowCostCase rc;
  const MotionGraph& g = rc.model.graph();
  const int far = rc.model.node(rc.m.index(29, 19)), goal = rc.model.node(rc.m.index(0, 0));
  auto same = [](const GoalOrder& a, const GoalOrder& b) {
    return a.goal_node == b.goal_node && a.node_of_pos == b.node_of_pos &&
           a.pos_of_node == b.pos_of_node && a.offsets == b.offsets && a.targets == b.targets &&
           a.move_kind == b.move_kind && a.first_later == b.first_later;
  };
  // Another goal and other costs first, so the recycled buffers hold other contents.
  auto old = MakeGoalOrder(g, far);
  const GoalOrder* buffers = old.get();
  const auto fresh = MakeGoalOrder(g, goal, rc.cost);
  const auto recycled = MakeGoalOrder(g, goal, rc.cost, std::move(old));
  EXPECT_EQ(recycled.get(), buffers);
  EXPECT_TRUE(same(*recycled, *fresh));
  auto shared = MakeGoalOrder(g, far);
  const auto keep = shared;  // a second owner: not recycled
  const GoalOrder before = *shared;
  const auto other = MakeGoalOrder(g, goal, rc.cost, shared);
  EXPECT_NE(other.get(), keep.get());
  EXPECT_TRUE(same(*keep, before));
  EXPECT_TRUE(same(*other, *fresh));
}
}  // namespace
}  // namespace rabrl

namespace rabrl {
namespace {
// V0 in an order: the soft value over each position's earlier neighbours only, by the
// definition (the monotone pass), in long double.
std::vector<long double> MonotoneKeys(const MotionGraph& g, const GoalOrder& o,
                                      const std::vector<double>& cost) {
  std::vector<long double> k(o.size(), 0.0L);
  for (int p = 1; p < o.size(); ++p) {
    long double z = 0.0L;
    for (int e = o.offsets[p]; e < o.first_later[p]; ++e) {
      const int t = o.targets[e];
      const long double len = o.diagonal(e) ? std::sqrt(2.0L) : 1.0L;
      z += std::exp(-len * cost[g.row_of_node[o.node_of_pos[t]]] - k[t]);
    }
    k[p] = -std::log(z);
  }
  return k;
}

TEST(SoftValueIteration, SoftOrdersFollowTheSoftCostToGo) {
  // MakeSoftGoalOrder settles nodes by the soft value over their settled neighbours: along the
  // order, V0 (computed here from the order by its definition) never falls more than a bucket,
  // an eighth of the cheapest move, below an earlier position's (costs above ln 8, so that no
  // key falls below the bucket being settled); every position > 0 has an earlier neighbour;
  // moves are sorted by target position. The cost order of the same costs breaks the first
  // property by far (it sorts by the cheapest path, not by V0).
  const RowCostCase rc;
  const MotionGraph& g = rc.model.graph();
  const int goal = rc.model.node(rc.m.index(0, 0));
  std::vector<double> cost = rc.cost;
  for (double& c : cost) c += 1.5;  // cheapest 2.5 > ln 8
  const double delta = 2.5 / 8;
  auto worst_fall = [&](const GoalOrder& o) {
    const std::vector<long double> k = MonotoneKeys(g, o, cost);
    long double running = 0.0L, fall = 0.0L;
    for (int p = 0; p < o.size(); ++p) {
      fall = std::max(fall, running - k[p]);
      running = std::max(running, k[p]);
    }
    return static_cast<double>(fall);
  };
  const auto soft = MakeSoftGoalOrder(g, goal, cost);
  ASSERT_EQ(soft->size(), MakeGoalOrder(g, goal, cost)->size());  // the reachable nodes
  std::vector<int> seen(g.num_nodes(), 0);
  for (int p = 0; p < soft->size(); ++p) {
    ++seen[soft->node_of_pos[p]];
    EXPECT_EQ(soft->pos_of_node[soft->node_of_pos[p]], p);
    for (int e = soft->offsets[p] + 1; e < soft->offsets[p + 1]; ++e)
      EXPECT_LT(soft->targets[e - 1], soft->targets[e]);
    if (p > 0) {
      EXPECT_GT(soft->first_later[p], soft->offsets[p]) << p;
    }
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), soft->size());
  EXPECT_LE(worst_fall(*soft), delta + 1e-9);
  EXPECT_GT(worst_fall(*MakeGoalOrder(g, goal, cost)), 4 * delta);
  EXPECT_NE(test::ErrorOf([&] { MakeSoftGoalOrder(g, goal, {}); }).find("row costs"),
            std::string::npos);
}

TEST(SoftValueIteration, SoftOrderSolvesMatchTheGeometricOrderInFewerSweeps) {
  // The fixed point does not depend on the order: V in the soft order equals V in the goal's
  // geometric order to the tolerance, at every cell. On 128 x 128 terrain of 8 x 8 blocks
  // (grass, mud, asphalt; 20% obstacles) at tau = 3 (weights 3 w, base 3 b), whose
  // soft-optimal paths leave the cheapest paths' order, the soft order's full solve takes at
  // most half the cost order's sweeps.
  Rng rng(5);
  std::vector<std::string> rows = test::BlockTerrain(128, 0.2, rng);
  for (int r = 63; r <= 65; ++r) rows[r].replace(63, 3, "...");  // the goal's neighbourhood
  const FeatureMap m = test::CharMap(rows);
  const RobotModel model(m, SolverOptions{});
  const std::vector<double> w = {-3.0, -6.0, 0.0};
  const int goal_cell = m.index(64, 64);
  double kappa;
  const std::vector<double> cost = model.solver().RowCosts(w, &kappa, 6.0);
  const std::vector<double> base = {6.0};
  auto solve = [&](const std::shared_ptr<const GoalOrder>& o) {
    std::vector<SoftValues> out;
    model.solver().SolveBatch(o, {w}, &out, nullptr, &base);
    return out[0];
  };
  const SoftValues geo = solve(model.Order(goal_cell));
  const SoftValues by_cost = solve(MakeGoalOrder(model.graph(), model.node(goal_cell), cost));
  const SoftValues soft = solve(MakeSoftGoalOrder(model.graph(), model.node(goal_cell), cost));
  int reachable = 0;
  for (int n = 0; n < model.graph().num_nodes(); ++n) {
    if (std::isinf(geo.ValueAtNode(n))) {
      EXPECT_TRUE(std::isinf(soft.ValueAtNode(n))) << n;
      continue;
    }
    ++reachable;
    EXPECT_NEAR(soft.ValueAtNode(n), geo.ValueAtNode(n), 2e-6) << n;
  }
  EXPECT_GT(reachable, 128 * 128 / 2);
  EXPECT_LE(2 * soft.summary.sweeps, by_cost.summary.sweeps)
      << soft.summary.sweeps << " against " << by_cost.summary.sweeps;
}
}  // namespace
}  // namespace rabrl

namespace rabrl {
namespace {
TEST(SoftValueIteration, TheRateIsTrustedOnlyFromSweepsInTheLinearRegime) {
  // 512 x 512 blocks, 20% obstacles, tau = 2.83 (weights 2.83 (-1, -1, 1), base 5.66), in the
  // vector's cost order: V0 is tens of nats above V in regions whose soft paths take another
  // route, the first sweeps' residuals fall by orders of magnitude each, and a rate q measured
  // across them is far too small. Trusted only when both residuals it compares are below 1
  // nat, the solves for V at 6 cells and the full solves (cost and soft orders) are within
  // max(tolerance, relative_tolerance |V|) of a solve converged to 1e-12 at every one of them
  // (a rate trusted from the last residual alone stopped these solves after 3 sweeps, up to
  // 288x their tolerance off).
  const int n = 512;
  Rng rng(7);
  const FeatureMap m = test::CentreGoalBlockMap(n, rng);
  SolverOptions tight;
  tight.tolerance = 1e-12;
  const RobotModel model(m, SolverOptions{}), reference(m, tight);
  const int goal = model.node(m.index(n / 2, n / 2));
  const std::vector<double> w = {-2.82843, -2.82843, 2.82843}, base = {5.65685};
  double kappa;
  const std::vector<double> cost = model.solver().RowCosts(w, &kappa, base[0]);
  const auto order = MakeGoalOrder(model.graph(), goal, cost);
  Rng pick(107);
  const std::vector<int> targets = test::RandomPositions(m, model.graph(), *order, pick, 6);
  std::vector<TargetValues> at;
  model.solver().SolveBatchAtTargets(order, {w}, targets, &at, &base);
  std::vector<SoftValues> exact, full, soft;
  reference.solver().SolveBatch(order, {w}, &exact, nullptr, &base);
  model.solver().SolveBatch(order, {w}, &full, nullptr, &base);
  model.solver().SolveBatch(MakeSoftGoalOrder(model.graph(), goal, cost), {w}, &soft, nullptr,
                            &base);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const int node = order->node_of_pos[targets[k]];
    const double v = exact[0].ValueAtNode(node);
    const double tol =
        std::max(model.options().tolerance, model.options().relative_tolerance * std::abs(v));
    EXPECT_NEAR(at[0].values[k], v, tol) << k << " after " << at[0].summary.sweeps;
    EXPECT_NEAR(full[0].ValueAtNode(node), v, model.options().tolerance) << k;
    EXPECT_NEAR(soft[0].ValueAtNode(node), v, model.options().tolerance) << k;
  }
}

TEST(SoftValueIteration, TheRateOfTheLastSweepServesWhereOnlyTheFirstWasLarge) {
  // tau = 8 (weights 8 (-1, -1, 1), base 16) in the vector's cost order: V0 is far above V
  // in a few cells, so the first sweep's residual is above 1 nat, and the rate over two
  // sweeps cannot be trusted at sweep 3; the second sweep's is below 1, so the rate of the
  // last sweep (r_3 / r_2) is. On 6 maps the solves for V at 6 cells then stop after 3
  // sweeps (4 of them took 4 with the two-sweep rate alone), each within max(tolerance,
  // relative_tolerance |V|) of a solve converged to 1e-12.
  const int n = 256;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    Rng rng(seed);
    const FeatureMap m = test::CentreGoalBlockMap(n, rng);
    SolverOptions tight;
    tight.tolerance = 1e-12;
    const RobotModel model(m, SolverOptions{}), reference(m, tight);
    const int goal = model.node(m.index(n / 2, n / 2));
    const std::vector<double> w = {-8, -8, 8}, base = {16};
    double kappa;
    const auto order =
        MakeGoalOrder(model.graph(), goal, model.solver().RowCosts(w, &kappa, base[0]));
    Rng pick(100 + seed);
    const std::vector<int> targets = test::RandomPositions(m, model.graph(), *order, pick, 6);
    std::vector<TargetValues> at;
    std::vector<SoftValues> exact;
    model.solver().SolveBatchAtTargets(order, {w}, targets, &at, &base);
    reference.solver().SolveBatch(order, {w}, &exact, nullptr, &base);
    EXPECT_TRUE(at[0].summary.targets_only) << seed;
    EXPECT_EQ(at[0].summary.sweeps, 3) << seed;
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const double v = exact[0].ValueAtNode(order->node_of_pos[targets[k]]);
      const double tol =
          std::max(model.options().tolerance, model.options().relative_tolerance * std::abs(v));
      EXPECT_NEAR(at[0].values[k], v, tol) << seed << " " << k;
    }
  }
}
}  // namespace
}  // namespace rabrl
