// The demonstrator's rationality tau: the likelihood against a dense solve, the quadrature's
// bounds and interpolant against closed forms, and the posterior against brute force over
// (w, tau).
#include "rabrl/rationality.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rabrl/costmap.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/maxent_irl.h"
#include "rabrl/planner.h"
#include "rabrl/posterior.h"
#include "rabrl/robot_model.h"
#include "test_util.h"

namespace rabrl {
namespace {

const std::vector<std::string> kRows = {"..g.m.", ".##gm.", "g..g..", "mm.#..", "..g..."};
// A training map with mud beside the road: drives stay on the road.
const std::vector<std::string> kTrain = {"gggmmgg", "g.....g", "g.gmm.g", "g.....g", "gggmmgg"};

Demonstration Path(const FeatureMap& m, const std::string& name, std::vector<Cell> cells) {
  Demonstration d{name, {}};
  for (Cell c : cells) d.cells.push_back(m.index(c));
  return d;
}

std::vector<Demonstration> RoadDemos(const FeatureMap& m) {
  return {Path(m, "a", {{1, 1}, {2, 1}, {3, 1}, {4, 1}, {5, 1}, {5, 2}, {5, 3}}),
          Path(m, "b", {{1, 3}, {1, 2}, {1, 1}, {2, 1}, {3, 1}, {4, 1}, {5, 1}})};
}

// sum over moves of l (kappa - r(s')), by hand
double PathCost(const FeatureMap& m, const std::vector<double>& w, double b,
                const std::vector<int>& cells) {
  double rmax = -INFINITY;
  auto r = [&](int i) {
    double s = 0;
    for (int k = 0; k < m.num_features(); ++k) s += w[k] * m.feature(k, i);
    return s;
  };
  for (int i = 0; i < m.num_cells(); ++i)
    if (!m.is_obstacle(i)) rmax = std::max(rmax, r(i));
  double c = 0;
  for (std::size_t k = 1; k < cells.size(); ++k) {
    const Cell a = m.cell(cells[k - 1]), z = m.cell(cells[k]);
    const double l = (a.col != z.col && a.row != z.row) ? std::sqrt(2.0) : 1.0;
    c += l * (rmax + b - r(cells[k]));
  }
  return c;
}

}  // namespace

TEST(Rationality, LikelihoodWithTauMatchesTheDenseSolve) {
  const FeatureMap m = test::CharMap(kRows);
  const RobotModel model(m, SolverOptions{});
  const Demonstration d = Path(m, "d", {{0, 4}, {1, 4}, {2, 3}, {2, 2}, {3, 2}, {4, 1}, {5, 0}});
  const std::vector<double> w = {-0.5, -1.5, 0.7};
  for (double tau : {1.0, 1.7, 6.0, 30.0}) {
    std::vector<double> tw = w;
    for (double& x : tw) x *= tau;
    const BatchEvaluation b =
        EvaluateBatch(model, {tw}, {d}, BatchQuantity::kLogLikelihood, 1, {}, {tau * 2.0});
    const auto logz = test::DenseLogZ(m, w, 2.0, d.goal(), tau);
    const double expected = -tau * PathCost(m, w, 2.0, d.cells) - logz[d.start()];
    EXPECT_NEAR(b.log_likelihood[0][0], expected, 1e-6 * std::max(1.0, std::abs(expected))) << tau;
  }
}

// The bound that lets the posterior skip a class before any solve (ComputeLikelihoodTable):
// the kLogLikelihoodBound at tau_max, B = V0 - tau_max C(xi), scaled by tau / tau_max and capped
// at 0, is above the dense solve's exact log likelihood at every tau <= tau_max.
TEST(Rationality, MonotoneBoundAtTauMaxBoundsTheLikelihoodAtEveryLowerTau) {
  const FeatureMap m = test::CharMap(kRows);
  const RobotModel model(m, SolverOptions{});
  const std::vector<Demonstration> demos = {
      Path(m, "d", {{0, 4}, {1, 4}, {2, 3}, {2, 2}, {3, 2}, {4, 1}, {5, 0}}),
      Path(m, "e", {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 0}})};
  const double tau_max = 10.0, b = 2.0;
  int compared = 0;
  for (const std::vector<double>& w :
       std::vector<std::vector<double>>{{-0.5, -1.5, 0.7}, {0.3, 0.2, -1}, {-2, 1, 0}, {0, 0, 0}}) {
    std::vector<double> tw = w;
    for (double& x : tw) x *= tau_max;
    const BatchEvaluation bound =
        EvaluateBatch(model, {tw}, demos, BatchQuantity::kLogLikelihoodBound, 1, {}, {tau_max * b});
    EXPECT_EQ(bound.sweeps, 0);
    for (std::size_t j = 0; j < demos.size(); ++j)
      for (double tau : {1.0, 2.0, 3.5, 6.0, 10.0}) {
        const auto logz = test::DenseLogZ(m, w, b, demos[j].goal(), tau);
        const double ell = -tau * PathCost(m, w, b, demos[j].cells) - logz[demos[j].start()];
        EXPECT_LE(ell, std::min(0.0, tau / tau_max * bound.log_likelihood[0][j]) + 1e-9)
            << tau << " " << j;
        ++compared;
      }
  }
  EXPECT_EQ(compared, 40);
}

TEST(Rationality, MinimumFiniteTauIsWhereTheRowSumBoundIsOne) {
  for (double b : {0.5, 2.0, 7.0}) {
    const double x = MinimumFiniteTau(b) * b;
    EXPECT_NEAR(4 * std::exp(-x) + 4 * std::exp(-std::sqrt(2.0) * x), 1.0, 1e-12);
  }
  RationalityOptions o;
  std::string e;
  EXPECT_TRUE(o.Validate(2.0, &e));
  o.tau_min = 0.5;  // 0.5 * 2 < 1.7627: Z may be infinite
  EXPECT_FALSE(o.Validate(2.0, &e));
  EXPECT_NE(e.find("finite"), std::string::npos) << e;
  o.tau_min = 3;
  o.tau_max = 2;
  EXPECT_FALSE(o.Validate(2.0, &e));
}

TEST(Rationality, CurveBoundsAndInterpolantOnAConcaveFunction) {
  EXPECT_EQ(TauCurve{}.LogAverage(), -INFINITY);  // no node (a class bounded away): no mass
  // ell(tau) = -a tau + c ln tau - d is concave in tau, peaked at tau = c / a.
  const double a = 3.0, c = 12.0, d = 5.0;
  auto f = [&](double u) { return -a * std::exp(u) + c * u - d; };
  const double lo = 0.0, hi = std::log(64.0);
  // The exact log-average over [lo, hi] in u, by a very fine Simpson rule.
  const int N = 200000;
  double m = -INFINITY;
  for (int i = 0; i <= N; ++i) m = std::max(m, f(lo + (hi - lo) * i / N));
  double s = 0;
  for (int i = 0; i <= N; ++i)
    s += (i == 0 || i == N ? 1 : (i % 2 ? 4 : 2)) * std::exp(f(lo + (hi - lo) * i / N) - m);
  const double exact = m + std::log(s * (hi - lo) / N / 3) - std::log(hi - lo);
  double previous_error = INFINITY;
  for (int nodes : {3, 9, 33, 129}) {
    TauCurve curve;
    for (int j = 0; j < nodes; ++j)
      curve.Add(lo + (hi - lo) * j / (nodes - 1), f(lo + (hi - lo) * j / (nodes - 1)));
    EXPECT_GE(curve.UpperBound(), m - 1e-12) << nodes;  // the true maximum is bounded
    EXPECT_LE(curve.LogAverageLowerBound(), exact + 1e-9) << nodes;
    const double error = std::abs(curve.LogAverage() - exact);
    EXPECT_LT(error, previous_error + 1e-12) << nodes;
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-5);
}

// Brute force: ell(w, tau) = beta sum_i log P(xi_i | w, tau) (beta may count copies) on 801 points
// of ln tau over [1, tau_max] from fresh solves at base tau b, per vector of the space.
std::vector<std::vector<double>> BruteForceEll(const FeatureMap& m, const RewardSpace& space,
                                               const std::vector<Demonstration>& demos, double beta,
                                               double tau_max) {
  const int N = 800;
  const double lo = 0.0, hi = std::log(tau_max);
  std::vector<std::vector<double>> ell(space.size(), std::vector<double>(N + 1));
  for (int q = 0; q <= N; ++q) {
    const double tau = std::exp(lo + (hi - lo) * q / N);
    SolverOptions so;
    so.base_cost = tau * 2.0;
    const RobotModel scaled(m, so);
    for (long i = 0; i < space.size(); ++i) {
      std::vector<double> tw = space.vector(i);
      for (double& x : tw) x *= tau;
      double s = 0;
      for (const auto& d : demos) s += scaled.Evaluate(tw, d).log_likelihood;
      ell[i][q] = beta * s;
    }
  }
  return ell;
}

// Each vector's likelihood: the Simpson average of exp(ell) over ln tau's uniform prior.
std::vector<double> BruteForceAverage(const std::vector<std::vector<double>>& ell) {
  std::vector<double> brute(ell.size());
  for (std::size_t i = 0; i < ell.size(); ++i) {
    const int N = static_cast<int>(ell[i].size()) - 1;
    double mx = -INFINITY, s = 0;
    for (double v : ell[i]) mx = std::max(mx, v);
    for (int q = 0; q <= N; ++q)
      s += (q == 0 || q == N ? 1 : (q % 2 ? 4 : 2)) * std::exp(ell[i][q] - mx);
    brute[i] = mx + std::log(s / N / 3);
  }
  return brute;
}

// tau's posterior median by brute force: the density per unit of ln tau is the prior-weighted
// sum of exp(ell) over the vectors, its CDF by the trapezoid rule.
double BruteForceTauMedian(const std::vector<std::vector<double>>& ell,
                           const std::vector<double>& log_prior, double tau_max) {
  const int N = static_cast<int>(ell[0].size()) - 1;
  double mx = -INFINITY;
  for (std::size_t i = 0; i < ell.size(); ++i)
    for (double v : ell[i]) mx = std::max(mx, v + log_prior[i]);
  std::vector<double> dens(N + 1, 0.0);
  for (std::size_t i = 0; i < ell.size(); ++i)
    for (int q = 0; q <= N; ++q) dens[q] += std::exp(ell[i][q] + log_prior[i] - mx);
  std::vector<double> cdf(N + 1, 0.0);
  for (int q = 1; q <= N; ++q) cdf[q] = cdf[q - 1] + 0.5 * (dens[q] + dens[q - 1]);
  const double h = std::log(tau_max) / N;
  for (int q = 1; q <= N; ++q)
    if (cdf[q] >= 0.5 * cdf[N]) {
      const double f = (0.5 * cdf[N] - cdf[q - 1]) / (cdf[q] - cdf[q - 1]);
      return std::exp((q - 1 + f) * h);
    }
  return tau_max;
}

TEST(Rationality, PosteriorMatchesBruteForceOverWAndTau) {
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  const auto demos = RoadDemos(m);
  PosteriorOptions o;
  o.rationality.tau_max = 16.0;
  const RewardSpace space = MakeRewardSpace(m, o);
  ASSERT_EQ(space.size(), 64 - 27);
  const std::vector<double> brute = BruteForceAverage(BruteForceEll(m, space, demos, 0.3, 16.0));
  for (PriorKind kind : {PriorKind::kUniform, PriorKind::kDirichlet}) {
    o.prior = kind;
    o.alpha = {2.0, 1.2, 4.0};
    const Posterior p = ComputePosterior(model, demos, o);
    const auto lp = LogPrior(space, kind, o.alpha);
    const Posterior b = PosteriorFromLogTerms(space, lp, brute, o.epsilon);
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < 4; ++j)
        EXPECT_NEAR(p.uncertainty[k].marginal[j], b.uncertainty[k].marginal[j], 1e-3)
            << PriorKindToString(kind) << " " << k << " " << j;
      EXPECT_NEAR(p.uncertainty[k].entropy, b.uncertainty[k].entropy, 5e-3);
      EXPECT_EQ(p.uncertainty[k].rule, b.uncertainty[k].rule);
    }
    EXPECT_EQ(p.map_vector, b.map_vector);
    // Refining further (a 100x tighter tolerance) changes no marginal by more than 1e-3.
    PosteriorOptions fine = o;
    fine.rationality.marginal_tolerance = 1e-5;
    const Posterior f = ComputePosterior(model, demos, fine);
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 4; ++j)
        EXPECT_NEAR(p.uncertainty[k].marginal[j], f.uncertainty[k].marginal[j], 1e-3);
  }
}

// The left piece [tau_min, tau_0] of a class is bisected toward tau_min and solved at tau_min
// only where it could matter (ComputeLikelihoodTable): with careful drives (tau's mass well
// inside the range) no class gets a node at tau_min, with careless ones (a detour through mud,
// tau's mass near tau_min) the leading class does; both against brute force over (w, tau),
// marginals and tau's median.
TEST(Rationality, TheLowerEndIsSolvedOnlyWhereItCanMatter) {
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  // Straight drives along the road (each the only shortest path), and a road drive with one that
  // wanders through the mud and grass to its goal.
  const std::vector<Demonstration> careful = {
      Path(m, "r1", {{1, 1}, {2, 1}, {3, 1}, {4, 1}, {5, 1}}),
      Path(m, "r3", {{5, 3}, {4, 3}, {3, 3}, {2, 3}, {1, 3}})};
  const std::vector<Demonstration> careless = {
      Path(m, "a", {{1, 1}, {2, 1}, {3, 1}, {4, 1}, {5, 1}, {5, 2}, {5, 3}}), Path(m, "w",
                                                                                   {{1, 3},
                                                                                    {2, 2},
                                                                                    {3, 2},
                                                                                    {4, 2},
                                                                                    {4, 3},
                                                                                    {3, 3},
                                                                                    {2, 3},
                                                                                    {3, 4},
                                                                                    {4, 4},
                                                                                    {5, 4},
                                                                                    {5, 3}})};
  for (const bool wander : {false, true}) {
    const auto& drives = wander ? careless : careful;
    // The careful drives 500 times each: below tau = 1.7 their likelihood is 40 nats below its
    // top.
    const int copies = wander ? 1 : 500;
    std::vector<Demonstration> demos;
    for (int c = 0; c < copies; ++c) demos.insert(demos.end(), drives.begin(), drives.end());
    PosteriorOptions o;
    o.beta = 1.0;
    o.rationality.tau_max = 64.0;
    const RewardSpace space = MakeRewardSpace(m, o);
    const auto ell = BruteForceEll(m, space, drives, o.beta * copies, 64.0);
    const auto lp = LogPrior(space, o.prior, o.alpha);
    const Posterior b = PosteriorFromLogTerms(space, lp, BruteForceAverage(ell), o.epsilon);
    const double median = BruteForceTauMedian(ell, lp, 64.0);
    const Posterior p = ComputePosterior(model, demos, o);
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 4; ++j)
        EXPECT_NEAR(p.uncertainty[k].marginal[j], b.uncertainty[k].marginal[j], 1e-3)
            << wander << " " << k << " " << j;
    EXPECT_EQ(p.map_vector, b.map_vector);
    EXPECT_NEAR(p.tau.median, median, 2e-3 * median) << wander;
    // The leading class's first node.
    const LikelihoodTable t = ComputeLikelihoodTable(model, space, demos, o, {lp});
    long best = 0;
    for (long i = 0; i < space.size(); ++i)
      if (lp[i] + p.log_likelihood[i] > lp[best] + p.log_likelihood[best]) best = i;
    const double first = t.curves[t.class_of[best]].u().front();
    std::printf(
        "%s drives: tau median %.4f (brute force %.4f), leading class's first node tau = "
        "%.4f, %ld solves\n",
        wander ? "careless" : "careful", p.tau.median, median, std::exp(first), t.solves);
    if (wander) {
      EXPECT_LT(median, 1.5);
      EXPECT_EQ(first, 0.0);  // tau_min = 1
    } else {
      EXPECT_GT(median, 3.0);
      EXPECT_GT(first, 0.0);
      for (const TauCurve& c : t.curves) EXPECT_TRUE(c.u().empty() || c.u().front() > 0.0);
    }
  }
}

// Classes bounded away before any solve (their monotone bound, ComputeLikelihoodTable) are
// never solved and carry no mass; in a run that prunes nothing (prune_margin 1e6: every class
// at every node) their posterior mass is below e^-30 each, and the marginals agree to the
// quadrature's tolerance.
TEST(Rationality, ClassesBoundedAwayBeforeAnySolveAreNegligible) {
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  const auto demos = RoadDemos(m);
  PosteriorOptions o;
  o.values = {-3, -2, -1, 0, 1, 2};
  o.beta = 1.0;
  o.rationality.tau_max = 8.0;
  const Posterior p = ComputePosterior(model, demos, o);
  PosteriorOptions all = o;
  all.rationality.prune_margin = 1e6;
  const Posterior full = ComputePosterior(model, demos, all);
  EXPECT_EQ(full.never_solved_classes, 0);
  EXPECT_EQ(full.pruned_classes, 0);
  std::printf("%ld of %ld classes bounded away before any solve; %ld solves against %ld\n",
              p.never_solved_classes, p.distinct_vectors, p.solves, full.solves);
  ASSERT_GT(p.never_solved_classes, 0);
  EXPECT_LT(p.solves, full.solves);
  long never = 0;
  double mass = 0;
  for (std::size_t i = 0; i < p.vectors.size(); ++i) {
    if (std::isfinite(p.log_likelihood[i]) || p.log_prior[i] == -INFINITY) continue;
    ++never;
    EXPECT_EQ(p.log_likelihood[i], -INFINITY);
    EXPECT_EQ(p.posterior[i], 0.0);
    EXPECT_LT(full.log_posterior[i], -30.0) << i;
    mass += full.posterior[i];
  }
  EXPECT_GE(never, p.never_solved_classes);
  EXPECT_LT(mass, 1e-11);
  for (int k = 0; k < 3; ++k)
    for (std::size_t j = 0; j < o.values.size(); ++j)
      EXPECT_NEAR(p.uncertainty[k].marginal[j], full.uncertainty[k].marginal[j], 1e-3);
}

TEST(Rationality, RoadDrivesRankMudBelowTheRoad) {
  // Mud lies on the training map beside the road and the drives avoid it: with tau learned
  // the road is the best terrain, certain, and mud is ranked no higher.
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  const Posterior p = ComputePosterior(model, RoadDemos(m), PosteriorOptions{});
  EXPECT_LE(p.map_vector[1], p.map_vector[2]);
  EXPECT_LE(p.selected[1], p.selected[2]);
  EXPECT_EQ(p.map_vector[2], 1.0);
  EXPECT_TRUE(p.tau.marginalised);
}

TEST(Rationality, MaxEntTauGradientMatchesFiniteDifferences) {
  const FeatureMap m = test::CharMap(kRows);
  SolverOptions so;
  so.tolerance = 1e-11;
  const RobotModel model(m, so);
  const std::vector<Demonstration> demos = {
      Path(m, "d", {{0, 4}, {1, 4}, {2, 3}, {2, 2}, {3, 2}, {4, 1}, {5, 0}})};
  const std::vector<double> w = {-0.4, -1.2, 0.5};
  const double tau = 2.5;
  std::vector<double> g;
  MaxEntObjective(model, demos, w, &g, 1, tau, true);
  ASSERT_EQ(g.size(), 4u);
  const double h = 1e-5;
  for (int k = 0; k < 3; ++k) {
    auto wp = w, wm = w;
    wp[k] += h;
    wm[k] -= h;
    const double fd = (MaxEntObjective(model, demos, wp, nullptr, 1, tau) -
                       MaxEntObjective(model, demos, wm, nullptr, 1, tau)) /
                      (2 * h);
    EXPECT_NEAR(g[k], fd, 1e-5 * std::max(1.0, std::abs(fd))) << k;
  }
  const double fd = (MaxEntObjective(model, demos, w, nullptr, 1, tau * std::exp(h)) -
                     MaxEntObjective(model, demos, w, nullptr, 1, tau * std::exp(-h))) /
                    (2 * h);
  EXPECT_NEAR(g[3], fd, 1e-5 * std::max(1.0, std::abs(fd)));
}

TEST(Rationality, MaxEntLearnsTauAndLeavesAFeatureWithoutCellsAtItsInitialWeight) {
  // kTrain without mud: mud has no cell, so its weight stays exactly at w0.
  std::vector<std::string> rows = kTrain;
  for (auto& r : rows)
    for (auto& c : r)
      if (c == 'm') c = 'g';
  const FeatureMap m = test::CharMap(rows);
  const RobotModel model(m, SolverOptions{});
  MaxEntIrlOptions o;
  o.initial_weights = {0.0, -0.7, 0.0};
  const auto r = FitMaxEntIrl(model, RoadDemos(m), o);
  EXPECT_EQ(r.weights[1], -0.7);
  EXPECT_GT(r.weights[2], r.weights[0]);  // asphalt above grass
  EXPECT_GE(r.tau, o.tau_min);
  EXPECT_LE(r.tau, o.tau_max);
}

}  // namespace rabrl

namespace rabrl {

TEST(Rationality, SmallExampleRanksMudNoHigherThanAsphalt) {
  // examples/small: three drives along the asphalt road past mud and grass. Without tau the MAP
  // vector had mud = +1 (above asphalt) with H(mud) = 0.22.
  const FeatureMap m = io::ReadMap(std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml");
  const auto demos =
      io::ReadDemonstrations(std::string(RABRL_SOURCE_DIR) + "/examples/small/demos.csv", m);
  const RobotModel model(m, SolverOptions{});
  const int mud = m.feature_index("mud"), asphalt = m.feature_index("asphalt");
  for (PriorKind kind : {PriorKind::kUniform, PriorKind::kFlat}) {
    PosteriorOptions o;
    o.prior = kind;
    const Posterior p = ComputePosterior(model, demos, o);
    EXPECT_LE(p.map_vector[mud], p.map_vector[asphalt]) << PriorKindToString(kind);
    EXPECT_LE(p.selected[mud], p.selected[asphalt]) << PriorKindToString(kind);
  }
}

TEST(Rationality, ASingleSeenClassIsCertainAndTheUnseenAreUnknown) {
  // A ground-only training area: asphalt everywhere (and walls). Grass and mud have no cell.
  const FeatureMap m = test::CharMap({"......", "..##..", "......", "......"});
  const RobotModel model(m, SolverOptions{});
  const std::vector<Demonstration> demos = {
      Path(m, "a", {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 1}, {5, 2}}),
      Path(m, "b", {{0, 3}, {1, 2}, {2, 2}, {3, 2}, {4, 2}, {5, 3}})};
  for (PriorKind kind : {PriorKind::kUniform, PriorKind::kFlat}) {
    PosteriorOptions o;
    o.prior = kind;
    const Posterior p = ComputePosterior(model, demos, o);
    EXPECT_LE(p.uncertainty[2].entropy, 0.05);
    EXPECT_EQ(p.selected[2], 1.0);
    for (int k : {0, 1}) {
      EXPECT_EQ(p.uncertainty[k].entropy, 1.0) << k;
      EXPECT_EQ(p.uncertainty[k].rule, "lowest");
      EXPECT_EQ(p.selected[k], -2.0);
    }
  }
}

}  // namespace rabrl

namespace rabrl {
namespace {

// One world in metres (24 m x 16 m): an asphalt road across it and one up its right side, a
// mud patch and a building beside the road, grass elsewhere; drives along the road's centre
// lines. Rasterized at `res` metres per cell (cell centres classified, poses sampled densely
// along the polylines and binned into cells).
struct Raster {
  FeatureMap map;
  std::vector<Demonstration> demos;
};
Raster RasterizeWorld(double res) {
  const double W = 24, H = 16;
  const int w = static_cast<int>(std::lround(W / res)), h = static_cast<int>(std::lround(H / res));
  auto cls = [](double x, double y) {
    if (x >= 2 && x < 6 && y >= 1 && y < 4) return 3;        // building
    if ((y >= 6 && y < 9) || (x >= 16 && x < 19)) return 2;  // asphalt
    if (x >= 4 && x < 12 && y >= 9 && y < 11) return 1;      // mud
    return 0;                                                // grass
  };
  std::vector<int> labels(static_cast<std::size_t>(w) * h);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) labels[r * w + c] = cls((c + 0.5) * res, H - (r + 0.5) * res);
  Raster out{FeatureMap::FromLabels(w, h, res, Origin{},
                                    {{"grass", {0, 128, 0}, false, 0},
                                     {"mud", {139, 69, 19}, false, 1},
                                     {"asphalt", {128, 128, 128}, false, 2},
                                     {"building", {0, 0, 0}, true, -1}},
                                    labels),
             {}};
  const std::vector<std::vector<std::pair<double, double>>> lines = {
      {{0.5, 7.5}, {23.5, 7.5}},
      {{17.5, 0.5}, {17.5, 7.5}, {0.5, 7.5}},
      {{23.5, 7.5}, {17.5, 7.5}, {17.5, 15.5}}};
  const char* names[] = {"d1", "d2", "d3"};
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const auto& line = lines[k];
    Demonstration d{names[k], {}};
    for (std::size_t s = 0; s + 1 < line.size(); ++s) {
      const auto [x0, y0] = line[s];
      const auto [x1, y1] = line[s + 1];
      const int steps = static_cast<int>(std::ceil(std::hypot(x1 - x0, y1 - y0) / (res / 4)));
      for (int i = 0; i <= steps; ++i) {
        const double x = x0 + (x1 - x0) * i / steps, y = y0 + (y1 - y0) * i / steps;
        const int cell = out.map.index(static_cast<int>(x / res), static_cast<int>((H - y) / res));
        if (d.cells.empty() || d.cells.back() != cell) d.cells.push_back(cell);
      }
    }
    out.demos.push_back(d);
  }
  return out;
}

}  // namespace

TEST(Rationality, ConclusionsDoNotDependOnTheGridResolution) {
  // The same world and drives at 0.25, 0.5 and 1 m per cell: the same ordering of the selected
  // weights and the same set of features at H >= 1 - epsilon.
  std::vector<std::vector<double>> selected;
  std::vector<std::vector<bool>> uncertain;
  for (double res : {0.25, 0.5, 1.0}) {
    const Raster r = RasterizeWorld(res);
    const RobotModel model(r.map, SolverOptions{});
    PosteriorOptions o;
    const Posterior p = ComputePosterior(model, r.demos, o);
    selected.push_back(p.selected);
    std::vector<bool> u;
    for (const auto& f : p.uncertainty) u.push_back(f.entropy >= 1 - o.epsilon);
    uncertain.push_back(u);
    EXPECT_GT(p.selected[2], std::max(p.selected[0], p.selected[1])) << res;  // the road
  }
  for (std::size_t i = 1; i < selected.size(); ++i) {
    EXPECT_EQ(uncertain[i], uncertain[0]) << i;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        EXPECT_EQ(selected[i][a] < selected[i][b], selected[0][a] < selected[0][b])
            << i << " " << a << " " << b;
  }
}

}  // namespace rabrl

namespace rabrl {

TEST(Rationality, PlannedDrivesPushTauToTheTopAndSaySo) {
  // A* paths are as deterministic as drives get: tau's posterior reaches the top of its range,
  // and the posterior says so.
  const FeatureMap m = io::ReadMap(std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml");
  const Costmap cm = MakeCostmap(m, {-1, -2, 1}, 2.0);
  AStarPlanner planner(cm);
  std::vector<Demonstration> demos;
  const std::vector<std::pair<Cell, Cell>> ends = {
      {{2, 27}, {38, 1}}, {{1, 14}, {38, 14}}, {{20, 28}, {20, 0}}};
  for (const auto& [a, b] : ends) demos.push_back({"a", planner.Plan(a, b).cells});
  const RobotModel model(m, SolverOptions{});
  const Posterior p = ComputePosterior(model, demos, PosteriorOptions{});
  EXPECT_TRUE(p.tau.at_upper_end) << p.tau.BriefReport();
  EXPECT_NE(p.tau.BriefReport().find("upper end"), std::string::npos);
  EXPECT_GT(p.tau.median, 8.0);
}

}  // namespace rabrl
