#include "rabrl/feature_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "rabrl/error.h"
#include "test_util.h"

namespace rabrl {

TEST(FeatureMap, WorldCellFollowsMapServer) {
  // 4 x 3 cells at 0.5 m, lower-left corner at (-10, -20).
  FeatureMap m(4, 3, 0.5, {-10.0, -20.0, 0.0}, {"a"});
  // The lower-left cell is image row 2 (the bottom row), column 0; its centre is origin + 0.25.
  const auto c = m.world_to_cell(-10.0 + 0.25, -20.0 + 0.25);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(*c, (Cell{0, 2}));
  const auto xy = m.cell_to_world({0, 2});
  EXPECT_DOUBLE_EQ(xy[0], -9.75);
  EXPECT_DOUBLE_EQ(xy[1], -19.75);
  // Top-right cell centre: x = -10 + 3.5 * 0.5, y = -20 + 2.5 * 0.5.
  const auto tr = m.cell_to_world({3, 0});
  EXPECT_DOUBLE_EQ(tr[0], -8.25);
  EXPECT_DOUBLE_EQ(tr[1], -18.75);
  EXPECT_EQ(*m.world_to_cell(tr[0], tr[1]), (Cell{3, 0}));
  // Cell edges: the lower-left corner belongs to the cell, the far edges do not.
  EXPECT_TRUE(m.world_to_cell(-10.0, -20.0).has_value());
  EXPECT_FALSE(m.world_to_cell(-8.0, -19.0).has_value());
  EXPECT_FALSE(m.world_to_cell(-10.01, -19.0).has_value());
  EXPECT_FALSE(m.world_to_cell(std::nan(""), 0).has_value());
}

TEST(FeatureMap, RejectsBadGeometry) {
  EXPECT_THROW(FeatureMap(0, 3, 0.5, {}, {"a"}), Error);
  EXPECT_THROW(FeatureMap(3, 3, -1.0, {}, {"a"}), Error);
  EXPECT_THROW(FeatureMap(3, 3, 1.0, {0, 0, 0.3}, {"a"}), Error);
  EXPECT_THROW(FeatureMap(3, 3, 1.0, {}, {"a", "a"}), Error);
}

TEST(FeatureMap, LabelsAreOneHotAndObstaclesAreNotFeatures) {
  const FeatureMap m = test::CharMap({"g.#", "m.."});
  EXPECT_EQ(m.num_features(), 3);
  EXPECT_EQ(m.feature_names()[2], "asphalt");
  EXPECT_TRUE(m.is_obstacle(m.index(2, 0)));
  EXPECT_EQ(m.feature(0, m.index(0, 0)), 1.0f);
  EXPECT_EQ(m.feature(2, m.index(0, 0)), 0.0f);
  EXPECT_EQ(m.feature(1, m.index(0, 1)), 1.0f);
  for (int f = 0; f < 3; ++f) EXPECT_EQ(m.feature(f, m.index(2, 0)), 0.0f);
  const auto counts = m.class_cell_counts();
  EXPECT_EQ(counts[0].second, 1);  // grass
  EXPECT_EQ(counts[1].second, 1);  // mud
  EXPECT_EQ(counts[2].second, 3);  // asphalt
  EXPECT_EQ(counts[3].second, 1);  // building
}

TEST(FeatureMap, ClassWithoutCellsIsStillAFeature) {
  const FeatureMap m = test::CharMap({"g..", "..."});
  EXPECT_EQ(m.feature_index("mud"), 1);
  EXPECT_EQ(m.class_cell_counts()[1].second, 0);
}

TEST(FeatureMap, SetLabelKeepsLayersConsistent) {
  FeatureMap m = test::CharMap({"g.", ".."});
  m.set_label(0, m.class_index("mud"));
  EXPECT_EQ(m.feature(0, 0), 0.0f);
  EXPECT_EQ(m.feature(1, 0), 1.0f);
  m.set_label(0, m.class_index("building"));
  EXPECT_TRUE(m.is_obstacle(0));
  EXPECT_EQ(m.feature(1, 0), 0.0f);
}

}  // namespace rabrl
