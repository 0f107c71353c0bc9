#include "rabrl/risk.h"

#include <gtest/gtest.h>

#include "rabrl/error.h"
#include "test_util.h"

namespace rabrl {

TEST(Risk, FractionOfPathCellsOnTheDangerousClass) {
  const FeatureMap m = test::CharMap({"g.m.", "mm.#"});
  // Path (0,0) g, (1,0) ., (2,0) m, (2,1) ., (1,1) m: 2 of 5 cells on mud.
  const std::vector<int> path = {m.index(0, 0), m.index(1, 0), m.index(2, 0), m.index(2, 1),
                                 m.index(1, 1)};
  EXPECT_DOUBLE_EQ(Risk(m, path, "mud"), 2.0 / 5.0);
  EXPECT_DOUBLE_EQ(ClassFraction(m, path, "asphalt"), 2.0 / 5.0);
  EXPECT_DOUBLE_EQ(ClassFraction(m, path, "grass"), 1.0 / 5.0);
  EXPECT_EQ(TerrainNames(m), (std::vector<std::string>{"grass", "mud", "asphalt"}));
  EXPECT_NE(test::ErrorOf([&] { Risk(m, path, "lava"); }).find("lava"), std::string::npos);
  EXPECT_THROW(Risk(m, {}, "mud"), Error);
}

TEST(Risk, LayeredMapsUseFeatureAboveOneHalf) {
  FeatureMap m(3, 1, 1.0, {}, {"mud", "slope"});
  m.set_feature(0, 0, 0.9f);
  m.set_feature(0, 1, 0.5f);  // not above one half
  m.set_feature(0, 2, 0.51f);
  EXPECT_DOUBLE_EQ(Risk(m, {0, 1, 2}, "mud"), 2.0 / 3.0);
  EXPECT_EQ(TerrainNames(m), (std::vector<std::string>{"mud", "slope"}));
}

}  // namespace rabrl
