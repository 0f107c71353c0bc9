#include "rabrl/prior.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rabrl/error.h"

namespace rabrl {

TEST(Prior, ModifiedUniformIsEq11) {
  const RewardSpace s({"grass", "mud", "asphalt"}, {-2, -1, 0, 1});
  const auto lp = LogPrior(s, PriorKind::kUniform);
  double total = 0.0;
  for (long i = 0; i < s.size(); ++i) {
    const auto w = s.vector(i);
    if (w[0] == w[1] && w[1] == w[2]) {
      EXPECT_EQ(lp[i], -INFINITY);
    } else {
      EXPECT_DOUBLE_EQ(std::exp(lp[i]), 1.0 / 60.0);  // 1 / (|R| - |W|) = 1 / (64 - 4)
    }
    total += std::exp(lp[i]);
  }
  EXPECT_NEAR(total, 1.0, 1e-12);
  EXPECT_THROW(LogPrior(RewardSpace({"a"}, {0, 1}), PriorKind::kUniform), Error);
}

TEST(Prior, DirichletIsEq12WithSoftmax) {
  const RewardSpace s({"grass", "mud", "asphalt"}, {-2, -1, 0, 1});
  const std::vector<double> alpha = {2.0, 1.2, 4.0};
  const auto lp = LogPrior(s, PriorKind::kDirichlet, alpha);
  // Direct evaluation: prod softmax(w)_i^(alpha_i - 1) / B(alpha), normalised over R.
  const double beta_fn = std::tgamma(2.0) * std::tgamma(1.2) * std::tgamma(4.0) / std::tgamma(7.2);
  std::vector<double> p(s.size());
  double z = 0.0;
  for (long i = 0; i < s.size(); ++i) {
    const auto w = s.vector(i);
    const double e = std::exp(w[0]) + std::exp(w[1]) + std::exp(w[2]);
    p[i] = 1.0 / beta_fn;
    for (int k = 0; k < 3; ++k) p[i] *= std::pow(std::exp(w[k]) / e, alpha[k] - 1.0);
    z += p[i];
  }
  for (long i = 0; i < s.size(); ++i) EXPECT_NEAR(std::exp(lp[i]), p[i] / z, 1e-12);
  // It prefers asphalt high: (grass=-2, mud=-2, asphalt=1) beats (1, -2, -2).
  EXPECT_GT(lp[0 * 16 + 0 * 4 + 3], lp[3 * 16 + 0 * 4 + 0]);
}

TEST(Prior, DirichletRefusesAlphaAtMostOne) {
  const RewardSpace s({"a", "b"}, {0, 1});
  EXPECT_THROW(LogPrior(s, PriorKind::kDirichlet, {2.0, 1.0}), Error);
  EXPECT_THROW(LogPrior(s, PriorKind::kDirichlet, {2.0, 0.5}), Error);
  EXPECT_THROW(LogPrior(s, PriorKind::kDirichlet, {2.0}), Error);
  EXPECT_THROW(LogPrior(s, PriorKind::kDirichlet, {}), Error);
}

TEST(Prior, FlatAndNames) {
  const RewardSpace s({"a", "b"}, {0, 1, 2});
  for (double v : LogPrior(s, PriorKind::kFlat)) EXPECT_DOUBLE_EQ(v, -std::log(9.0));
  PriorKind k;
  EXPECT_TRUE(StringToPriorKind("dirichlet", &k));
  EXPECT_EQ(k, PriorKind::kDirichlet);
  EXPECT_STREQ(PriorKindToString(PriorKind::kUniform), "uniform");
  EXPECT_FALSE(StringToPriorKind("gaussian", &k));
}

}  // namespace rabrl

namespace rabrl {

TEST(Prior, UniformUnderTheGaugeExcludesOnlyAFlatSeenBlock) {
  const std::vector<double> W = {-2, -1, 0, 1};
  // Two seen features (a, c), one unseen (b): excluded are a = c = max W, any b.
  const RewardSpace s({"a", "b", "c"}, W, {true, false, true}, Gauge::kSeenMax);
  const auto lp = LogPrior(s, PriorKind::kUniform);
  long kept = 0;
  for (long i = 0; i < s.size(); ++i) {
    const auto w = s.vector(i);
    const bool flat = w[0] == 1 && w[2] == 1;
    EXPECT_EQ(lp[i] == -INFINITY, flat) << i;
    kept += !flat;
  }
  for (long i = 0; i < s.size(); ++i)
    if (lp[i] != -INFINITY) {
      EXPECT_NEAR(lp[i], -std::log(static_cast<double>(kept)), 1e-15);
    }
  // One seen feature: nothing is excluded, the unseen block stays exactly uniform.
  const RewardSpace one({"a", "b"}, W, {true, false}, Gauge::kSeenMax);
  for (double v : LogPrior(one, PriorKind::kUniform)) EXPECT_EQ(v, -std::log(4.0));
}

}  // namespace rabrl
