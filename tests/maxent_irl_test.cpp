#include "rabrl/maxent_irl.h"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "rabrl/random.h"
#include "test_util.h"

namespace rabrl {

namespace {

// An n x n map of random terrain: 8% obstacles, then grass, mud and asphalt.
FeatureMap RandomTerrain(int n, Rng& rng) {
  std::vector<std::string> rows(n, std::string(n, '.'));
  for (auto& r : rows)
    for (auto& c : r) {
      const double u = rng.uniform();
      c = u < 0.08 ? '#' : u < 0.45 ? 'g' : u < 0.65 ? 'm' : '.';
    }
  return test::CharMap(rows);
}

// per_goal paths sampled from `sampler` under w toward each of `goals` random goal cells, from
// random starts that reach them.
std::vector<Demonstration> SampledPaths(const RobotModel& sampler, const std::vector<double>& w,
                                        int goals, int per_goal, Rng& rng) {
  const FeatureMap& m = sampler.map();
  std::vector<int> free;
  for (int i = 0; i < m.num_cells(); ++i)
    if (!m.is_obstacle(i)) free.push_back(i);
  std::vector<Demonstration> demos;
  for (int g = 0; g < goals; ++g) {
    const int goal = free[rng.below(free.size())];
    const SoftValues sv = sampler.Solve(w, goal);
    for (int s = 0; s < per_goal; ++s) {
      int start;
      do start = free[rng.below(free.size())];
      while (start == goal || sv.ValueAtNode(sampler.graph().node_of_cell[start]) == INFINITY);
      demos.push_back({"s", sampler.SamplePath(sv, start, rng)});
    }
  }
  return demos;
}

}  // namespace

TEST(MaxEntIrl, RecoversTrueWeightsFromSampledPaths) {
  // A random terrain map; 200 paths sampled from the model with known w*.
  Rng rng(2024);
  const FeatureMap m = RandomTerrain(16, rng);
  const RobotModel model(m, SolverOptions{});
  const std::vector<double> truth = {-0.8, -2.0, 0.5};
  const std::vector<Demonstration> demos = SampledPaths(model, truth, 10, 20, rng);
  const MaxEntIrlResult r = FitMaxEntIrl(model, demos, MaxEntIrlOptions{});
  EXPECT_TRUE(r.summary.converged) << r.summary.FullReport();
  // Identified up to a common shift: compare centred vectors.
  const double mt = (truth[0] + truth[1] + truth[2]) / 3;
  const double mr = (r.weights[0] + r.weights[1] + r.weights[2]) / 3;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.weights[k] - mr, truth[k] - mt, 0.2) << k;
  // The truth is not better than the fit.
  EXPECT_GE(r.summary.log_likelihood, MaxEntObjective(model, demos, truth, nullptr, 0) - 1e-6);
}

// On a tau range that excludes the data's own, the fit must stop on the nearer bound with the
// Karush-Kuhn-Tucker conditions: tau on the bound, the objective's slope in ln tau pointing out
// of the range, and w the optimum of the fit with tau fixed there.
TEST(MaxEntIrl, TauOnABoundMeetsTheBoundConstrainedOptimum) {
  Rng rng(77);
  const FeatureMap m = RandomTerrain(12, rng);
  const RobotModel model(m, SolverOptions{});
  // 60 paths sampled at rationality tau: the cost field tau (kappa_w - r_w), weights tau w with
  // base cost tau b.
  auto sample = [&](double tau) {
    SolverOptions so;
    so.base_cost = tau * model.options().base_cost;
    const RobotModel sampler(m, so);
    return SampledPaths(sampler, {-0.8 * tau, -2.0 * tau, 0.5 * tau}, 6, 10, rng);
  };
  // (data's tau, range, the bound expected, the sign of dL/dln tau there)
  for (const auto& [data_tau, lo, hi, bound, outward] :
       {std::tuple{1.0, 2.0, 8.0, 2.0, -1.0}, std::tuple{6.0, 1.0, 2.0, 2.0, 1.0}}) {
    const std::vector<Demonstration> demos = sample(data_tau);
    MaxEntIrlOptions o;
    o.tau_min = lo;
    o.tau_max = hi;
    o.initial_tau = lo;
    const MaxEntIrlResult r = FitMaxEntIrl(model, demos, o);
    EXPECT_TRUE(r.summary.converged) << r.summary.FullReport();
    EXPECT_TRUE(r.summary.tau_at_bound);
    EXPECT_NEAR(r.tau, bound, 1e-12 * bound);
    std::vector<double> grad;
    const double ll = MaxEntObjective(model, demos, r.weights, &grad, 0, r.tau, true);
    EXPECT_GT(outward * grad[3], 1e-3) << "dL/dln tau = " << grad[3] << " at tau " << r.tau;
    // w: the optimum with tau held at the bound (a separate fit, tau not learned).
    MaxEntIrlOptions fixed;
    fixed.learn_tau = false;
    fixed.tau_min = fixed.tau_max = fixed.initial_tau = bound;
    const MaxEntIrlResult rf = FitMaxEntIrl(model, demos, fixed);
    EXPECT_NEAR(ll, rf.summary.log_likelihood, 1e-6 * std::abs(ll));
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(r.weights[k], rf.weights[k], 1e-3) << k;
      EXPECT_LT(std::abs(grad[k]), 1e-3) << k;  // stationary in w
    }
  }
}

TEST(MaxEntIrl, UnseenFeatureKeepsItsInitialWeightExactly) {
  // No mud anywhere: mud's gradient is exactly 0, so it keeps w0 (the paper's observation).
  const FeatureMap m = test::CharMap({"...gggg", ".#.g..g", "...g..g", "......."});
  const RobotModel model(m, SolverOptions{});
  std::vector<Demonstration> demos = {
      {"a",
       {m.index(0, 0), m.index(0, 1), m.index(0, 2), m.index(1, 3), m.index(2, 3), m.index(3, 3)}},
      {"b",
       {m.index(6, 3), m.index(5, 3), m.index(4, 3), m.index(3, 3), m.index(2, 2), m.index(2, 1)}}};
  MaxEntIrlOptions o;
  o.initial_weights = {0.0, 0.0, 0.0};
  MaxEntIrlResult r = FitMaxEntIrl(model, demos, o);
  EXPECT_EQ(r.weights[1], 0.0);
  EXPECT_GT(r.weights[2], r.weights[0]);  // asphalt preferred over grass
  o.initial_weights = {0.0, 0.37, 0.0};
  r = FitMaxEntIrl(model, demos, o);
  EXPECT_EQ(r.weights[1], 0.37);
  EXPECT_GT(r.summary.iterations, 0);
}

TEST(MaxEntIrl, OptionsValidate) {
  MaxEntIrlOptions o;
  std::string e;
  EXPECT_TRUE(o.Validate(&e));
  o.gradient_tolerance = 0;
  EXPECT_FALSE(o.Validate(&e));
  o = MaxEntIrlOptions{};
  o.initial_weights = {0.0, NAN, 0.0};
  EXPECT_FALSE(o.Validate(&e));
  EXPECT_NE(e.find("finite"), std::string::npos);
  o = MaxEntIrlOptions{};
  o.memory = 0;
  EXPECT_FALSE(o.Validate(&e));
}

}  // namespace rabrl
