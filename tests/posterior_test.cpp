#include "rabrl/posterior.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rabrl/error.h"
#include "rabrl/maxent_irl.h"
#include "test_util.h"

namespace rabrl {
namespace {

// A training map without mud: asphalt road along the bottom and a column, grass elsewhere.
const std::vector<std::string> kTrain = {"g.gggggg", "g.gg##gg", "g.gggggg", "g.gggggg",
                                         "........"};

std::vector<Demonstration> RoadDemos(const FeatureMap& m) {
  Demonstration a{"a", {}}, b{"b", {}};
  for (int r = 0; r <= 4; ++r) a.cells.push_back(m.index(1, r));
  for (int c = 2; c <= 7; ++c) a.cells.push_back(m.index(c, 4));
  for (int c = 7; c >= 1; --c) b.cells.push_back(m.index(c, 4));
  for (int r = 3; r >= 0; --r) b.cells.push_back(m.index(1, r));
  return {a, b};
}

}  // namespace

TEST(Posterior, SumsToOneAndZeroPriorMeansZeroPosterior) {
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  PosteriorOptions o;
  const Posterior p = ComputePosterior(model, RoadDemos(m), o);
  double s = 0.0;
  for (std::size_t i = 0; i < p.posterior.size(); ++i) {
    s += p.posterior[i];
    if (p.log_prior[i] == -INFINITY) {
      EXPECT_EQ(p.posterior[i], 0.0);
    }
  }
  EXPECT_NEAR(s, 1.0, 1e-12);
  for (const auto& u : p.uncertainty) {
    double t = 0.0;
    for (double v : u.marginal) t += v;
    EXPECT_NEAR(t, 1.0, 1e-12);
  }
}

TEST(Posterior, BetaZeroGivesThePrior) {
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  PosteriorOptions o;
  o.beta = 0.0;
  o.prior = PriorKind::kDirichlet;
  o.alpha = {2.0, 1.2, 4.0};
  const Posterior p = ComputePosterior(model, RoadDemos(m), o);
  for (std::size_t i = 0; i < p.posterior.size(); ++i)
    EXPECT_NEAR(p.posterior[i], std::exp(p.log_prior[i]), 1e-14);
}

TEST(Posterior, PermutingDemonstrationsChangesNothing) {
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  auto demos = RoadDemos(m);
  const Posterior a = ComputePosterior(model, demos, PosteriorOptions{});
  std::swap(demos[0], demos[1]);
  const Posterior b = ComputePosterior(model, demos, PosteriorOptions{});
  for (std::size_t i = 0; i < a.posterior.size(); ++i) {
    EXPECT_NEAR(a.posterior[i], b.posterior[i], 1e-14);
    if (std::isfinite(a.log_posterior[i])) {
      EXPECT_NEAR(a.log_posterior[i], b.log_posterior[i], 1e-9);
    }
  }
  EXPECT_EQ(a.selected, b.selected);
}

TEST(Posterior, MatchesAnIndependentComputation) {
  // log P(w | D) from per-vector likelihoods of the robot model and Eq. 11, by hand.
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  const auto demos = RoadDemos(m);
  PosteriorOptions o;  // the paper's form: W^D, tau fixed at 1
  o.beta = 0.3;
  o.gauge = Gauge::kNone;
  o.rationality.tau_min = o.rationality.tau_max = 1.0;
  const Posterior p = ComputePosterior(model, demos, o);
  const RewardSpace space(m.feature_names(), o.values);
  std::vector<double> joint(space.size());
  // The posterior's solves stop once V at each start is within max(1e-6, 1e-6 |V|) (the
  // solver's guarantee), the full solves here within 1e-6: the log posterior may differ by
  // twice beta times the sum of those, for the vector and for the normaliser.
  double max_error = 0.0;
  for (long i = 0; i < space.size(); ++i) {
    const auto w = space.vector(i);
    const bool equal = w[0] == w[1] && w[1] == w[2];
    double ll = 0.0, e = 0.0;
    for (const auto& d : demos) {
      const DemoEvaluation ev = model.Evaluate(w, d);
      ll += ev.log_likelihood;
      e += 2.0 * std::max(1e-6, 1e-6 * std::abs(ev.log_partition));
    }
    max_error = std::max(max_error, 0.3 * e);
    joint[i] = equal ? -INFINITY : std::log(1.0 / 60.0) + 0.3 * ll;
  }
  double mx = -INFINITY;
  for (double v : joint) mx = std::max(mx, v);
  double z = 0.0;
  for (double v : joint) z += std::exp(v - mx);
  for (long i = 0; i < space.size(); ++i) {
    const double expected = std::exp(joint[i] - mx) / z;
    EXPECT_NEAR(p.posterior[i], expected, 2.0 * max_error * expected + 1e-15);
  }
  EXPECT_LT(max_error, 1e-3);  // a tolerance that still tells a wrong formula apart
}

TEST(Posterior, UnseenFeatureWithFlatPriorIsExactlyUniform) {
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  for (double eps : {0.0, 0.01, 0.5, 1.0}) {
    PosteriorOptions o;
    o.prior = PriorKind::kFlat;
    o.epsilon = eps;
    const Posterior p = ComputePosterior(model, RoadDemos(m), o);
    const auto& mud = p.uncertainty[1];
    for (double v : mud.marginal) EXPECT_EQ(v, 0.25);
    EXPECT_EQ(mud.entropy, 1.0);
    EXPECT_EQ(mud.selected, -2.0);
    EXPECT_EQ(mud.rule, "lowest");
  }
}

TEST(Posterior, SelectionAtTheThresholdBoundary) {
  const RewardSpace s({"a", "b"}, {-1, 0, 1});
  // A posterior whose feature-a marginal is (0.5, 0.25, 0.25): H = 1.5 / log2 3.
  std::vector<double> lp(9, -INFINITY), ll(9, 0.0);
  lp[0] = std::log(0.5);   // (-1, -1)
  lp[3] = std::log(0.25);  // (0, -1)
  lp[7] = std::log(0.25);  // (1, 0)
  // H exactly 1 - epsilon: take H from the computation itself; for H >= 0.5 the subtractions
  // 1 - H and 1 - (1 - H) are exact (Sterbenz), so the comparison sees H >= H.
  const double h = PosteriorFromLogTerms(s, lp, ll, 0.0).uncertainty[0].entropy;
  EXPECT_NEAR(h, 1.5 / std::log2(3.0), 1e-15);
  ASSERT_GE(h, 0.5);
  const Posterior at = PosteriorFromLogTerms(s, lp, ll, 1.0 - h);
  EXPECT_EQ(at.uncertainty[0].entropy, h);
  EXPECT_EQ(at.uncertainty[0].rule, "lowest");
  const Posterior above = PosteriorFromLogTerms(s, lp, ll, 1.0 - h - 1e-9);
  EXPECT_EQ(above.uncertainty[0].rule, "mean");
  EXPECT_NEAR(above.uncertainty[0].selected, -0.5 + 0.25, 1e-12);  // E[w_a]
  const Posterior e1 = PosteriorFromLogTerms(s, lp, ll, 1.0);      // every feature gets the lowest
  EXPECT_EQ(e1.selected, (std::vector<double>{-1, -1}));
  const Posterior e0 = PosteriorFromLogTerms(s, lp, ll, 0.0);  // only an exactly uniform one
  EXPECT_EQ(e0.uncertainty[0].rule, "mean");
  EXPECT_EQ(e0.map_vector, (std::vector<double>{-1, -1}));
}

TEST(Posterior, PaperPatternOnATrainingMapWithoutMud) {
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  const auto demos = RoadDemos(m);
  PosteriorOptions o;  // uniform prior, W = {-2..1}, beta 0.3, epsilon 0.01
  const Posterior u = ComputePosterior(model, demos, o);
  const auto& g = u.uncertainty[0];
  const auto& mud = u.uncertainty[1];
  const auto& a = u.uncertainty[2];
  EXPECT_GT(mud.entropy, g.entropy);
  EXPECT_GT(mud.entropy, a.entropy);
  EXPECT_EQ(mud.selected, -2.0);
  EXPECT_LT(mud.selected, g.selected);
  EXPECT_LT(mud.selected, a.selected);
  // A Dirichlet prior that prefers asphalt keeps mud below asphalt.
  o.prior = PriorKind::kDirichlet;
  o.alpha = {2.0, 1.2, 4.0};
  const Posterior d = ComputePosterior(model, demos, o);
  EXPECT_LT(d.selected[1], d.selected[2]);
  // MaxEnt leaves mud at exactly its initial 0.
  const auto r = FitMaxEntIrl(model, demos, MaxEntIrlOptions{});
  EXPECT_EQ(r.weights[1], 0.0);
}

TEST(Posterior, PaperLikelihoodIsEq10) {
  const FeatureMap m = test::CharMap(kTrain);
  const RobotModel model(m, SolverOptions{});
  const auto demos = RoadDemos(m);
  PosteriorOptions o;
  o.likelihood = LikelihoodKind::kPaper;
  o.prior = PriorKind::kFlat;
  o.gauge = Gauge::kNone;
  const Posterior p = ComputePosterior(model, demos, o);
  const RewardSpace space(m.feature_names(), o.values);
  for (long i : {5L, 22L, 47L}) {
    const auto w = space.vector(i);
    double s = 0.0;
    for (const auto& d : demos) {
      const auto ev = model.Evaluate(w, d);
      for (int k = 0; k < 3; ++k) s += w[k] * ev.expected_feature_counts[k];
    }
    EXPECT_NEAR(p.log_likelihood[i], 0.3 * s, 1e-9);
  }
}

TEST(Posterior, OptionsValidate) {
  PosteriorOptions o;
  std::string e;
  EXPECT_TRUE(o.Validate(&e));
  o.beta = 1.5;
  EXPECT_FALSE(o.Validate(&e));
  o.beta = 0.3;
  o.epsilon = -0.1;
  EXPECT_FALSE(o.Validate(&e));
  LikelihoodKind k;
  EXPECT_TRUE(StringToLikelihoodKind("paper", &k));
  EXPECT_EQ(k, LikelihoodKind::kPaper);
}

}  // namespace rabrl

namespace rabrl {

TEST(Posterior, GaugeNeedsALabelMapAndAutoKeepsWToTheDOtherwise) {
  // Feature layers whose sum differs between cells: a common shift of the weights changes
  // costs, so one vector per shift class would lose models.
  FeatureMap layers(4, 3, 1.0, Origin{}, {"slope", "roughness"});
  for (int i = 0; i < layers.num_cells(); ++i) {
    layers.set_feature(0, i, 0.1 * (i % 4));
    layers.set_feature(1, i, 0.3 * (i / 4));
  }
  EXPECT_FALSE(IsShiftInvariant(layers));
  PosteriorOptions o;
  const RewardSpace automatic = MakeRewardSpace(layers, o);
  EXPECT_EQ(automatic.gauge(), Gauge::kNone);
  EXPECT_EQ(automatic.size(), 16);
  o.gauge = Gauge::kSeenMax;
  EXPECT_NE(test::ErrorOf([&] { MakeRewardSpace(layers, o); }).find("label map"),
            std::string::npos);
  // A label map is shift invariant, and auto picks the gauge there.
  const FeatureMap labels = test::CharMap(kTrain);
  EXPECT_TRUE(IsShiftInvariant(labels));
  EXPECT_EQ(MakeRewardSpace(labels, PosteriorOptions{}).gauge(), Gauge::kSeenMax);
}

}  // namespace rabrl
