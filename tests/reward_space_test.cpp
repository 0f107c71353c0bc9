#include "rabrl/reward_space.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rabrl/error.h"

namespace rabrl {

TEST(RewardSpace, EnumeratesLikeDigits) {
  const RewardSpace s({"grass", "mud", "asphalt"}, {1, -2, 0, -1});
  EXPECT_EQ(s.size(), 64);
  EXPECT_EQ(s.values(), (std::vector<double>{-2, -1, 0, 1}));
  EXPECT_EQ(s.vector(0), (std::vector<double>{-2, -2, -2}));
  EXPECT_EQ(s.vector(1), (std::vector<double>{-2, -2, -1}));
  EXPECT_EQ(s.vector(4), (std::vector<double>{-2, -1, -2}));
  EXPECT_EQ(s.vector(63), (std::vector<double>{1, 1, 1}));
  for (long i = 0; i < s.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(s.values()[s.digit(i, k)], s.vector(i)[k]);
}

TEST(RewardSpace, NonUniformValues) {
  const RewardSpace s({"grass", "water"}, {-10, -1, 0});
  EXPECT_EQ(s.size(), 9);
  EXPECT_EQ(s.vector(3), (std::vector<double>{-1, -10}));
}

TEST(RewardSpace, RefusesBadSpaces) {
  EXPECT_THROW(RewardSpace({"a"}, {}), Error);
  EXPECT_THROW(RewardSpace({"a"}, {1, 1}), Error);
  EXPECT_THROW(RewardSpace({"a"}, {1, INFINITY}), Error);
  try {
    RewardSpace({"a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "k"}, {-2, -1, 0, 1});
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("4194304"), std::string::npos) << m;  // 4^11
    EXPECT_NE(m.find("--max-vectors"), std::string::npos) << m;
  }
  EXPECT_NO_THROW(RewardSpace({"a", "b", "c"}, {-2, -1, 0, 1}, 64));
  EXPECT_THROW(RewardSpace({"a", "b", "c"}, {-2, -1, 0, 1}, 63), Error);
}

}  // namespace rabrl

namespace rabrl {

TEST(RewardSpace, GaugeKeepsOneVectorPerShiftClass) {
  // Brute force over W^D: two vectors are shift-equivalent on the training map when their seen
  // weights differ by a constant and their unseen weights are equal... and the gauge must hold
  // exactly one of each class whose seen block can be shifted to reach max W.
  const std::vector<double> W = {-2, -1, 0, 1};
  for (const std::vector<bool>& seen :
       {std::vector<bool>{true, true, true}, std::vector<bool>{true, false, true},
        std::vector<bool>{false, true, false}}) {
    const RewardSpace g({"a", "b", "c"}, W, seen, Gauge::kSeenMax);
    const RewardSpace full({"a", "b", "c"}, W);
    int S = 0;
    for (bool s : seen) S += s;
    EXPECT_EQ(g.size(), std::lround(std::pow(4, 3 - S) * (std::pow(4, S) - std::pow(3, S))));
    auto equivalent = [&](const std::vector<double>& x, const std::vector<double>& y) {
      double shift = NAN;
      for (int k = 0; k < 3; ++k) {
        if (!seen[k]) {
          if (x[k] != y[k]) return false;
          continue;
        }
        if (std::isnan(shift)) shift = y[k] - x[k];
        if (y[k] - x[k] != shift) return false;
      }
      return true;
    };
    for (long i = 0; i < g.size(); ++i) {
      const auto w = g.vector(i);
      double best = -INFINITY;
      for (int k = 0; k < 3; ++k)
        if (seen[k]) best = std::max(best, w[k]);
      EXPECT_EQ(best, 1.0);
      for (long j = i + 1; j < g.size(); ++j) EXPECT_FALSE(equivalent(w, g.vector(j)));
    }
    // Every vector of W^D has its class represented.
    for (long i = 0; i < full.size(); ++i) {
      bool found = false;
      for (long j = 0; j < g.size() && !found; ++j) found = equivalent(full.vector(i), g.vector(j));
      EXPECT_TRUE(found) << i;
    }
  }
  EXPECT_THROW(RewardSpace({"a"}, W, {false}, Gauge::kSeenMax), Error);
}

}  // namespace rabrl
