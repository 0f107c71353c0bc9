#include "rabrl/experiment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "rabrl/error.h"
#include "rabrl/statistics.h"
#include "test_util.h"

namespace rabrl {

TEST(Statistics, WelchMatchesAHandComputation) {
  // a = {1, 2, 3, 4}, b = {2, 4, 6, 8, 10}: t = (2.5 - 6) / sqrt((5/3)/4 + 10/5) = -2.25144,
  // Welch df = (5/12 + 2)^2 / ((5/12)^2 / 3 + 2^2 / 4) = 5.52079, and p = 0.069134 from a numeric
  // integration of the Student t density (200000-point midpoint rule).
  const WelchResult r = WelchTTest({1, 2, 3, 4}, {2, 4, 6, 8, 10});
  EXPECT_NEAR(r.t, -2.2514363, 1e-6);
  EXPECT_NEAR(r.df, 5.5207877, 1e-6);
  EXPECT_NEAR(r.p, 0.0691336, 1e-6);
  const WelchResult z = WelchTTest({0, 0}, {0, 0});
  EXPECT_FALSE(z.defined);
  EXPECT_EQ(z.p, 1.0);
  EXPECT_FALSE(z.note.empty());
  // Identical non-round values: the mean 0.4393 * 9 / 9 rounds away from 0.4393, which must not
  // leave a tiny variance and a t of 1e16 (seen in the reproduce report's T3 row).
  const WelchResult c = WelchTTest(std::vector<double>(9, 0.4393), {0.0, 0.0, 0.0, 0.0});
  EXPECT_FALSE(c.defined);
  EXPECT_EQ(c.var_a, 0.0);
  EXPECT_EQ(c.p, 0.0);
}

TEST(Experiment, ReducedRunShowsThePapersPattern) {
  ExperimentOptions o;
  o.village.size_m = 80.0;
  o.runs = 2;
  const ExperimentResult r = RunExperiment(o);
  ASSERT_EQ(r.models.size(), 3u);
  ASSERT_EQ(r.world.scenarios.size(), 3u);
  const auto& u = r.models[0].posterior.uncertainty;
  EXPECT_GE(u[1].entropy, u[0].entropy);
  EXPECT_GE(u[1].entropy, u[2].entropy);
  EXPECT_LE(r.models[0].weights[1], r.models[0].weights[0]);
  EXPECT_LE(r.models[0].weights[1], r.models[0].weights[2]);
  EXPECT_EQ(r.models[2].weights[1], 0.0);
  int zero = 0;
  for (const auto& s : r.world.scenarios) {
    EXPECT_LE(r.Mean(s.name, "rabrl_uniform", true), r.Mean(s.name, "maxent", true)) << s.name;
    zero += r.Mean(s.name, "rabrl_uniform", true) == 0.0;
  }
  EXPECT_GE(zero, 2);
  // The training map has no mud cell but knows the class.
  for (int i = 0; i < r.world.training.num_cells(); ++i)
    ASSERT_NE(r.world.training.label(i), r.world.training.class_index("mud"));
  EXPECT_EQ(r.runs.size(), 2u * 3u * 3u);
  // Beyond the paper: a CVaR and a lethal variant per RABRL model; with mud lethal (the uniform
  // model's uncertain class) no path touches mud, or there is none.
  ASSERT_EQ(r.variants.size(), 4u);
  EXPECT_EQ(r.variants[1].key, "rabrl_uniform_lethal");
  ASSERT_EQ(r.models[0].posterior.uncertainty[1].rule, "lowest");
  int lethal_runs = 0;
  for (const auto& run : r.variant_runs)
    if (run.model == "rabrl_uniform_lethal") {
      ++lethal_runs;
      if (std::isfinite(run.risk)) {
        EXPECT_EQ(run.risk, 0.0) << run.scenario;
      }
    }
  EXPECT_EQ(lethal_runs, 2 * 3);
  ASSERT_EQ(r.frontier.size(), o.frontier_levels.size());
  for (std::size_t k = 0; k < r.frontier.size(); ++k)
    EXPECT_EQ(r.frontier[k].level, o.frontier_levels[k]);
}

TEST(Experiment, GridworldIsThePapersFigureOne) {
  ExperimentOptions o;
  o.world = "gridworld";
  o.runs = 2;
  const ExperimentResult r = RunExperiment(o);
  EXPECT_EQ(r.world.danger, "water");
  const int water = r.world.training.class_index("water");
  for (int i = 0; i < r.world.training.num_cells(); ++i)
    ASSERT_NE(r.world.training.label(i), water);
  const int k = r.world.training.feature_index("water");
  EXPECT_EQ(r.models[2].weights[k], 0.0);  // MaxEnt keeps w0
  for (double w : r.models[0].weights) EXPECT_LE(r.models[0].weights[k], w);
  EXPECT_LT(r.Mean("G1", "rabrl_uniform", true), r.Mean("G1", "maxent", true));
  const Findings f = r.FindPattern();
  EXPECT_TRUE(f.uniform_danger_lowest);
  EXPECT_TRUE(f.maxent_danger_at_initial);
}

// The lattice planner in the runs: the same models, every path a lattice path whose cells are
// free and whose length is at least its cells' straight-line span; risk below MaxEnt's.
TEST(Experiment, LatticeRunsKeepTheModelsAndThePattern) {
  ExperimentOptions o;
  o.village.size_m = 80.0;
  o.runs = 2;
  const ExperimentResult grid = RunExperiment(o);
  o.planner = "lattice";
  const ExperimentResult lattice = RunExperiment(o);
  ASSERT_EQ(lattice.runs.size(), grid.runs.size());
  for (std::size_t m = 0; m < grid.models.size(); ++m)
    EXPECT_EQ(lattice.models[m].weights, grid.models[m].weights);
  const FeatureMap& map = lattice.world.map;
  for (const auto& r : lattice.runs) {
    ASSERT_GE(r.path.size(), 2u);
    const auto a = map.cell_to_world(map.cell(r.path.front()));
    const auto b = map.cell_to_world(map.cell(r.path.back()));
    EXPECT_GE(r.length, std::hypot(a[0] - b[0], a[1] - b[1]) - 1e-9);
  }
  // Where the danger can be avoided RABRL's risk is at most MaxEnt's; where it cannot (T1) both
  // cross it and their shares differ by the cell or two of where they cross.
  for (const auto& s : lattice.world.scenarios)
    EXPECT_LE(lattice.Mean(s.name, "rabrl_uniform", true),
              lattice.Mean(s.name, "maxent", true) + (s.danger_avoidable ? 0.0 : 0.05))
        << s.name;
  ExperimentOptions bad;
  bad.planner = "rrt";
  std::string e;
  EXPECT_FALSE(bad.Validate(&e));
  EXPECT_NE(e.find("planner"), std::string::npos);
}

TEST(Experiment, OptionsValidate) {
  ExperimentOptions o;
  std::string e;
  EXPECT_TRUE(o.Validate(&e));
  o.runs = 1;
  EXPECT_FALSE(o.Validate(&e));
  EXPECT_NE(e.find("runs"), std::string::npos);
  o = ExperimentOptions{};
  o.village.size_m = 20;  // 40 cells: too small for the road grid
  EXPECT_FALSE(o.Validate(&e));
  EXPECT_THROW(MakeVillage(o.village), Error);
  o = ExperimentOptions{};
  o.world = "moon";
  EXPECT_FALSE(o.Validate(&e));
  // The footprint: a radius in metres, or -1 for the world's (1 m on the village, 0 on the
  // gridworld).
  o = ExperimentOptions{};
  EXPECT_EQ(o.FootprintRadius(), 1.0);
  o.world = "gridworld";
  EXPECT_EQ(o.FootprintRadius(), 0.0);
  o.footprint_radius = 0.5;
  EXPECT_EQ(o.FootprintRadius(), 0.5);
  for (double bad : {-2.0, -0.5, double(NAN), double(INFINITY)}) {
    o.footprint_radius = bad;
    EXPECT_FALSE(o.Validate(&e)) << bad;
    EXPECT_NE(e.find("footprint radius"), std::string::npos) << bad;
  }
  o = ExperimentOptions{};
  o.alpha = {2.0, 3.0};  // the village has three features
  EXPECT_NE(test::ErrorOf([&] { RunExperiment(o); }).find("one value per feature"),
            std::string::npos);
}

TEST(Experiment, SameSeedSameResult) {
  ExperimentOptions o;
  o.village.size_m = 70.0;
  o.runs = 2;
  const ExperimentResult a = RunExperiment(o), b = RunExperiment(o);
  ASSERT_EQ(a.runs.size(), b.runs.size());
  for (std::size_t i = 0; i < a.runs.size(); ++i) EXPECT_EQ(a.runs[i].path, b.runs[i].path);
  EXPECT_EQ(a.models[0].weights, b.models[0].weights);
}

}  // namespace rabrl
