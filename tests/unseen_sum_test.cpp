// The unseen features summed out (unseen_sum.h) against brute-force enumeration of the whole
// space (W^D or the seen-max gauge's), every prior, D <= 7 with 1-4 unseen features: the seen
// block's prior, every vector's prior, marginals, entropies, means, selected weights and the
// MAP vector's posterior, to 1e-12.
#include "rabrl/unseen_sum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "rabrl/error.h"
#include "rabrl/posterior.h"
#include "rabrl/random.h"
#include "rabrl/robot_model.h"
#include "test_util.h"

namespace rabrl {
namespace {

struct Case {
  std::vector<bool> seen;
  Gauge gauge;
  PriorKind prior;
};

std::vector<std::string> Names(std::size_t d) {
  std::vector<std::string> n;
  for (std::size_t k = 0; k < d; ++k) n.push_back(std::string(1, static_cast<char>('a' + k)));
  return n;
}

// The seen block's digits of vector i of a space, as a key.
std::vector<int> SeenDigits(const RewardSpace& s, long i) {
  std::vector<int> d;
  for (int k = 0; k < s.dimension(); ++k)
    if (s.seen()[k]) d.push_back(s.digit(i, k));
  return d;
}

void CheckCase(const Case& c, const std::vector<double>& W, std::uint64_t seed) {
  const auto names = Names(c.seen.size());
  const int D = static_cast<int>(names.size());
  std::vector<double> alpha;
  for (int k = 0; k < D; ++k) alpha.push_back(1.3 + 0.45 * k);  // distinct: no tie in the mode
  const std::vector<double> a = c.prior == PriorKind::kDirichlet ? alpha : std::vector<double>{};
  const RewardSpace full(names, W, c.seen, c.gauge);
  const RewardSpace block = RewardSpace::SumUnseen(names, W, c.seen, c.gauge);
  ASSERT_TRUE(block.sums_unseen());
  ASSERT_DOUBLE_EQ(block.full_size(), static_cast<double>(full.size()));
  // A log likelihood per seen block (random, spanning ~30 nats), shared by the vectors that
  // agree on it.
  Rng rng(seed);
  std::map<std::vector<int>, long> index;
  std::vector<double> block_ll(block.size());
  for (long i = 0; i < block.size(); ++i) {
    index[SeenDigits(block, i)] = i;
    block_ll[i] = -30.0 * rng.uniform();
  }
  std::vector<double> full_ll(full.size());
  std::vector<long> block_of(full.size());
  for (long i = 0; i < full.size(); ++i) {
    block_of[i] = index.at(SeenDigits(full, i));
    full_ll[i] = block_ll[block_of[i]];
  }
  const std::vector<double> full_lp = LogPrior(full, c.prior, a);
  const UnseenSum sum(block, c.prior, a);
  const std::vector<double> block_lp = sum.LogBlockPrior();
  EXPECT_EQ(LogPrior(block, c.prior, a), block_lp);
  // The seen block's prior is the whole prior summed over the unseen weights; every vector's
  // prior is the brute force's.
  std::vector<double> summed_lp(block.size(), -INFINITY);
  for (long i = 0; i < full.size(); ++i) {
    const double x = full_lp[i];
    double& s = summed_lp[block_of[i]];
    s = std::max(s, x) == -INFINITY ? -INFINITY
                                    : std::max(s, x) + std::log(std::exp(s - std::max(s, x)) +
                                                                std::exp(x - std::max(s, x)));
    std::vector<int> unseen;
    for (int k = 0; k < D; ++k)
      if (!c.seen[k]) unseen.push_back(full.digit(i, k));
    const double lp = sum.LogPrior(block_of[i], unseen);
    if (x == -INFINITY)
      EXPECT_EQ(lp, -INFINITY);
    else
      EXPECT_NEAR(lp, x, 1e-12);
  }
  for (long i = 0; i < block.size(); ++i) {
    if (summed_lp[i] == -INFINITY)
      EXPECT_EQ(block_lp[i], -INFINITY) << i;
    else
      EXPECT_NEAR(block_lp[i], summed_lp[i], 1e-12) << i;
  }
  for (long i = 0; i < full.size(); ++i)
    if (full_lp[i] == -INFINITY) full_ll[i] = NAN;
  for (long i = 0; i < block.size(); ++i)
    if (block_lp[i] == -INFINITY) block_ll[i] = NAN;
  const double eps = 0.05;
  const Posterior brute = PosteriorFromLogTerms(full, full_lp, full_ll, eps);
  const Posterior fast = PosteriorFromLogTerms(block, block_lp, block_ll, eps, &sum);
  for (int k = 0; k < D; ++k) {
    const auto& x = fast.uncertainty[k];
    const auto& y = brute.uncertainty[k];
    for (std::size_t v = 0; v < W.size(); ++v) EXPECT_NEAR(x.marginal[v], y.marginal[v], 1e-12);
    EXPECT_NEAR(x.entropy, y.entropy, 1e-12) << names[k];
    EXPECT_NEAR(x.mean, y.mean, 1e-12) << names[k];
    EXPECT_NEAR(x.selected, y.selected, 1e-12) << names[k];
    EXPECT_EQ(x.rule, y.rule) << names[k];
  }
  // The MAP vector: its posterior in the brute force is the largest (ties are possible under
  // the uniform and flat priors, whose unseen weights all tie).
  long at = -1;
  for (long i = 0; i < full.size(); ++i)
    if (full.vector(i) == fast.map_vector) at = i;
  ASSERT_GE(at, 0);
  double top = -INFINITY;
  for (double lp : brute.log_posterior) top = std::max(top, lp);
  EXPECT_NEAR(brute.log_posterior[at], top, 1e-12);
  if (c.prior == PriorKind::kDirichlet) {
    EXPECT_EQ(fast.map_vector, brute.map_vector);
  }
  // The seen block's posterior is the brute force's summed over the unseen weights.
  std::vector<double> mass(block.size(), 0.0);
  for (long i = 0; i < full.size(); ++i) mass[block_of[i]] += brute.posterior[i];
  for (long i = 0; i < block.size(); ++i) EXPECT_NEAR(fast.posterior[i], mass[i], 1e-12);
}

}  // namespace

TEST(UnseenSum, MatchesBruteForceEveryPriorAndGauge) {
  const std::vector<std::vector<bool>> layouts = {
      {true, false},                                   // 1 seen, 1 unseen
      {true, true, false},                             // 2 + 1
      {false, true, true, false},                      // 2 + 2, interleaved
      {true, false, true, false, false},               // 2 + 3
      {true, true, true, false, false, false, false},  // 3 + 4 (D = 7)
      {false, false, true, true, true, false, true},   // 4 + 3
  };
  std::uint64_t seed = 1;
  for (const auto& seen : layouts)
    for (Gauge g : {Gauge::kSeenMax, Gauge::kNone})
      for (PriorKind p : {PriorKind::kUniform, PriorKind::kDirichlet, PriorKind::kFlat}) {
        SCOPED_TRACE(testing::Message() << "D " << seen.size() << " gauge " << GaugeToString(g)
                                        << " prior " << PriorKindToString(p));
        CheckCase({seen, g, p}, {-2, -1, 0, 1}, seed++);
      }
}

TEST(UnseenSum, OtherValueSets) {
  // Three values, and five uneven ones (W need not be integers or symmetric).
  CheckCase({{true, true, false, false}, Gauge::kSeenMax, PriorKind::kDirichlet}, {-1, 0, 1}, 3);
  CheckCase({{true, false, true, false}, Gauge::kNone, PriorKind::kUniform}, {-1.5, 0, 0.25, 2}, 4);
  CheckCase({{true, false, false}, Gauge::kNone, PriorKind::kDirichlet}, {-3, -1, 0, 0.5, 1}, 5);
}

TEST(UnseenSum, UnseenMarginalsExactlyUniformWithoutCoupling) {
  // Flat, and uniform under the seen-max gauge: f, theta and g leave the unseen block a product
  // of uniform factors, whatever the likelihood.
  const auto names = Names(6);
  const std::vector<bool> seen = {true, true, false, false, false, false};
  for (PriorKind p : {PriorKind::kUniform, PriorKind::kFlat}) {
    const RewardSpace s = RewardSpace::SumUnseen(names, {-2, -1, 0, 1}, seen, Gauge::kSeenMax);
    const UnseenSum sum(s, p);
    std::vector<double> ll(s.size());
    for (long i = 0; i < s.size(); ++i) ll[i] = -static_cast<double>(i);
    for (const auto& m : sum.Marginals(ll))
      for (double x : m) EXPECT_EQ(x, 0.25);
  }
}

TEST(UnseenSum, ManyUnseenFeatures) {
  // 4 seen and 60 unseen features (D = 64): the whole space is 175 x 4^60 vectors. The
  // Dirichlet prior's programme is exact: with every unseen alpha equal the unseen features are
  // exchangeable, so each one's marginal is the same, and summing the seen block's prior over
  // the block gives 1.
  // (A name built as std::string("f") + ..., not "f" + std::to_string(k): GCC 12's -Wrestrict
  // misfires on the latter.)
  const auto n = [](int k) { return std::string("f").append(std::to_string(k)); };
  std::vector<std::string> names;
  std::vector<bool> seen;
  std::vector<double> alpha;
  for (int k = 0; k < 64; ++k) {
    names.push_back(n(k));
    seen.push_back(k < 4);
    alpha.push_back(k < 4 ? 2.0 + k : 1.5);
  }
  const RewardSpace s = RewardSpace::SumUnseen(names, {-2, -1, 0, 1}, seen, Gauge::kSeenMax);
  EXPECT_EQ(s.size(), 175);
  const UnseenSum sum(s, PriorKind::kDirichlet, alpha);
  const auto lp = sum.LogBlockPrior();
  double total = 0.0;
  for (double x : lp) total += std::exp(x);
  EXPECT_NEAR(total, 1.0, 1e-12);
  std::vector<double> ll(s.size());
  for (long i = 0; i < s.size(); ++i) ll[i] = -0.1 * static_cast<double>(i);
  const auto m = sum.Marginals(ll);
  ASSERT_EQ(m.size(), 60u);
  for (const auto& x : m)
    for (int v = 0; v < 4; ++v) EXPECT_NEAR(x[v], m[0][v], 1e-12);
  double one = 0.0;
  for (double x : m[0]) one += x;
  EXPECT_NEAR(one, 1.0, 1e-12);
}

// End to end: a training map without mud (kTrain-like), the posterior with the whole space
// enumerated against the one with mud summed out (max_vectors below the whole space), tau fixed
// so that both solve the same likelihood classes: every output to 1e-12.
TEST(UnseenSum, ComputePosteriorSummedMatchesEnumerated) {
  const FeatureMap m = test::CharMap({"g.gggggg", "g.gg##gg", "g.gggggg", "g.gggggg", "........"});
  Demonstration a{"a", {}}, b{"b", {}};
  for (int r = 0; r <= 4; ++r) a.cells.push_back(m.index(1, r));
  for (int c = 2; c <= 7; ++c) a.cells.push_back(m.index(c, 4));
  for (int c = 7; c >= 2; --c) b.cells.push_back(m.index(c, 4));
  const RobotModel model(m, SolverOptions{});
  for (Gauge g : {Gauge::kSeenMax, Gauge::kNone})
    for (PriorKind p : {PriorKind::kUniform, PriorKind::kDirichlet, PriorKind::kFlat}) {
      SCOPED_TRACE(testing::Message() << GaugeToString(g) << " " << PriorKindToString(p));
      PosteriorOptions o;
      o.gauge = g;
      o.prior = p;
      o.alpha = {2.0, 1.2, 4.0};
      o.rationality.tau_min = o.rationality.tau_max = 2.0;
      const Posterior full = ComputePosterior(model, {a, b}, o);
      o.max_vectors = g == Gauge::kSeenMax ? 10 : 20;  // whole space 28 or 64; seen block 7 or 16
      const Posterior sum = ComputePosterior(model, {a, b}, o);
      ASSERT_EQ(sum.summed, (std::vector<bool>{false, true, false}));
      EXPECT_EQ(sum.vectors.size(), g == Gauge::kSeenMax ? 7u : 16u);
      for (int k = 0; k < 3; ++k) {
        for (int v = 0; v < 4; ++v)
          EXPECT_NEAR(sum.uncertainty[k].marginal[v], full.uncertainty[k].marginal[v], 1e-12);
        EXPECT_NEAR(sum.selected[k], full.selected[k], 1e-12);
        EXPECT_NEAR(sum.mean_vector[k], full.mean_vector[k], 1e-12);
      }
      if (p == PriorKind::kDirichlet) {
        EXPECT_EQ(sum.map_vector, full.map_vector);
      }
    }
}

TEST(UnseenSum, RefusesASeenBlockOverTheLimitInOneLine) {
  const auto names = Names(8);
  const std::vector<bool> seen = {true, true, true, true, true, true, false, false};
  const std::string e = test::ErrorOf([&] {
    RewardSpace::SumUnseen(names, {-2, -1, 0, 1}, seen, Gauge::kSeenMax, 1000);
  });
  EXPECT_NE(e.find("seen block alone has 3367 vectors"), std::string::npos) << e;
  EXPECT_NE(e.find("6 seen features"), std::string::npos) << e;
  EXPECT_NE(e.find("--max-vectors"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

}  // namespace rabrl
