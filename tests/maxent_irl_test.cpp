#include "rabrl/maxent_irl.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rabrl/random.h"
#include "test_util.h"

namespace rabrl {

TEST(MaxEntIrl, RecoversTrueWeightsFromSampledPaths) {
  // A random terrain map; 200 paths sampled from the model with known w*.
  Rng rng(2024);
  std::vector<std::string> rows(16, std::string(16, '.'));
  for (auto& r : rows)
    for (auto& c : r) {
      const double u = rng.uniform();
      c = u < 0.08 ? '#' : u < 0.45 ? 'g' : u < 0.65 ? 'm' : '.';
    }
  const FeatureMap m = test::CharMap(rows);
  const RobotModel model(m, SolverOptions{});
  const std::vector<double> truth = {-0.8, -2.0, 0.5};
  std::vector<Demonstration> demos;
  std::vector<int> free;
  for (int i = 0; i < m.num_cells(); ++i)
    if (!m.is_obstacle(i)) free.push_back(i);
  for (int g = 0; g < 10; ++g) {
    const int goal = free[rng.below(free.size())];
    const SoftValues sv = model.Solve(truth, goal);
    for (int s = 0; s < 20; ++s) {
      int start;
      do start = free[rng.below(free.size())];
      while (start == goal || sv.ValueAtNode(model.graph().node_of_cell[start]) == INFINITY);
      demos.push_back({"s", model.SamplePath(sv, start, rng)});
    }
  }
  const MaxEntIrlResult r = FitMaxEntIrl(model, demos, MaxEntIrlOptions{});
  EXPECT_TRUE(r.summary.converged) << r.summary.FullReport();
  // Identified up to a common shift: compare centred vectors.
  const double mt = (truth[0] + truth[1] + truth[2]) / 3;
  const double mr = (r.weights[0] + r.weights[1] + r.weights[2]) / 3;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.weights[k] - mr, truth[k] - mt, 0.2) << k;
  // The truth is not better than the fit.
  EXPECT_GE(r.summary.log_likelihood, MaxEntObjective(model, demos, truth, nullptr, 0) - 1e-6);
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
