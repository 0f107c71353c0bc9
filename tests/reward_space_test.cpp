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
