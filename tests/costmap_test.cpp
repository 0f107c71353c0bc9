#include "rabrl/costmap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rabrl/error.h"
#include "rabrl/io.h"
#include "test_util.h"

namespace rabrl {

TEST(Costmap, CostIsRmaxMinusRewardPlusBase) {
  const FeatureMap m = test::CharMap({"g.m", "#.."});
  // w = (grass, mud, asphalt): r = -0.7, -1.25, 1 -> r_max = 1.
  const Costmap cm = MakeCostmap(m, {-0.7, -1.25, 1.0}, 2.0);
  EXPECT_DOUBLE_EQ(cm.cost[m.index(0, 0)], 1.0 + 0.7 + 2.0);
  EXPECT_DOUBLE_EQ(cm.cost[m.index(1, 0)], 2.0);
  EXPECT_DOUBLE_EQ(cm.cost[m.index(2, 0)], 1.0 + 1.25 + 2.0);
  EXPECT_TRUE(cm.is_lethal(m.index(0, 1)));
  // r_max is over cells present on the map: without asphalt, grass is the best terrain.
  const Costmap cm2 = MakeCostmap(test::CharMap({"gm"}), {-0.7, -1.25, 1.0}, 2.0);
  EXPECT_DOUBLE_EQ(cm2.cost[0], 2.0);
  EXPECT_DOUBLE_EQ(cm2.cost[1], 2.0 + 0.55);
}

TEST(Costmap, FootprintCostIsTheWorstTerrainUnderTheRobot) {
  // 11 x 11 cells of 0.5 m, cost 1, one cell of cost 5 at the centre and one lethal cell. A 1 m
  // footprint is 2 cells: the centres within 2 cells of the costly one are the 13 lattice points
  // with dx^2 + dy^2 <= 4 (1 + 4 + 4 + 4: the cell, 4 at distance 1, 4 diagonals at sqrt 2, 4
  // at distance 2). The lethal cell stays lethal and spreads nothing.
  Costmap cm{11, 11, 0.5, {}, std::vector<double>(121, 1.0), 2.0, 0.0};
  cm.cost[cm.index({5, 5})] = 5.0;
  cm.cost[cm.index({1, 1})] = Costmap::kLethal;
  const Costmap f = FootprintCostmap(cm, 1.0);
  int raised = 0;
  for (int row = 0; row < 11; ++row)
    for (int col = 0; col < 11; ++col) {
      const int i = cm.index({col, row});
      const int dx = col - 5, dy = row - 5;
      if (i == cm.index({1, 1})) {
        EXPECT_TRUE(f.is_lethal(i));
        continue;
      }
      EXPECT_EQ(f.cost[i], dx * dx + dy * dy <= 4 ? 5.0 : 1.0) << col << "," << row;
      raised += f.cost[i] == 5.0;
    }
  EXPECT_EQ(raised, 13);
  EXPECT_EQ(FootprintCostmap(cm, 0.0).cost, cm.cost);
  EXPECT_EQ(FootprintCostmap(cm, 0.49).cost, cm.cost);  // under a cell: the cell alone
  EXPECT_THROW(FootprintCostmap(cm, -1.0), Error);
  EXPECT_THROW(FootprintCostmap(cm, NAN), Error);
}

TEST(Costmap, RejectsBadInput) {
  const FeatureMap m = test::CharMap({"g."});
  EXPECT_THROW(MakeCostmap(m, {1.0, 2.0}), Error);
  EXPECT_THROW(MakeCostmap(m, {1.0, std::nan(""), 0.0}), Error);
  EXPECT_THROW(MakeCostmap(m, {1.0, 0.0, 0.0}, 0.0), Error);
  EXPECT_THROW(MakeCostmap(test::CharMap({"##"}), {1.0, 0.0, 0.0}), Error);
}

TEST(Costmap, PgmIsRosRawModeByteByByte) {
  const FeatureMap m = test::CharMap({"g.m", "#.g"}, 0.5);
  const Costmap cm = MakeCostmap(m, {-1.0, -2.0, 1.0}, 2.0);  // costs 4, 2, 5, lethal, 2, 4
  const std::string dir = test::TempDir("costmap_pgm");
  const auto files = io::WriteCostmap(cm, dir + "/c");
  std::ifstream in(files.pgm, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string header = "P5\n3 2\n255\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  ASSERT_EQ(bytes.size(), header.size() + 6);
  // Linear map of [2, 5] onto 1..99: v = 1 + round(98 (c - 2) / 3).
  const int expected[6] = {1 + 65, 1, 99, 100, 1, 1 + 65};
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(static_cast<unsigned char>(bytes[header.size() + i]), expected[i]) << i;
  // The YAML is map_server's, raw mode, with the geometry.
  std::ifstream y(files.yaml);
  std::string yaml((std::istreambuf_iterator<char>(y)), {});
  EXPECT_NE(yaml.find("image: c.pgm\n"), std::string::npos);
  EXPECT_NE(yaml.find("mode: raw\n"), std::string::npos);
  EXPECT_NE(yaml.find("resolution: 0.5\n"), std::string::npos);
  EXPECT_NE(yaml.find("origin: [0, 0, 0]\n"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(files.png));
  // The PNG is upscaled for people: ceil(512 / the longer side) pixels per cell, at most 16.
  const io::Image png = io::ReadImage(files.png);
  const int scale =
      std::min(16, (512 + std::max(cm.width, cm.height) - 1) / std::max(cm.width, cm.height));
  EXPECT_EQ(png.width, cm.width * scale);
  EXPECT_EQ(png.height, cm.height * scale);
  EXPECT_EQ(scale, 16);
  auto pixel = [&](int col, int row) {
    const std::size_t i = 3 * (static_cast<std::size_t>(row) * png.width + col);
    return std::array<int, 3>{png.pixels[i], png.pixels[i + 1], png.pixels[i + 2]};
  };
  // Cell (0, 1) is the obstacle: its whole 16 x 16 square is black; cells' squares are uniform.
  EXPECT_EQ(pixel(0, 16), (std::array<int, 3>{0, 0, 0}));
  EXPECT_EQ(pixel(15, 31), (std::array<int, 3>{0, 0, 0}));
  EXPECT_EQ(pixel(16, 0), pixel(31, 15));
  EXPECT_NE(pixel(16, 0), pixel(0, 0));  // cost 2 beside cost 4
  EXPECT_EQ(io::PngScale(40, 30), 13);
  EXPECT_EQ(io::PngScale(1024, 100), 1);
}

TEST(Costmap, NpyHoldsExactFloat32Costs) {
  const FeatureMap m = test::CharMap({"g.m", "#.g"});
  const Costmap cm = MakeCostmap(m, {-0.7, -1.25, 1.0}, 2.0);
  const std::string dir = test::TempDir("costmap_npy");
  const auto files = io::WriteCostmap(cm, dir + "/c");
  std::ifstream in(files.npy, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  ASSERT_EQ(bytes.substr(0, 6), "\x93NUMPY");
  const std::size_t hlen =
      static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  EXPECT_EQ((10 + hlen) % 64, 0u);
  EXPECT_NE(bytes.find("'shape': (2, 3)"), std::string::npos);
  ASSERT_EQ(bytes.size(), 10 + hlen + 6 * 4);
  for (int i = 0; i < 6; ++i) {
    float f;
    std::memcpy(&f, &bytes[10 + hlen + 4 * i], 4);
    if (cm.is_lethal(i)) {
      EXPECT_TRUE(std::isinf(f));
    } else {
      EXPECT_EQ(f, static_cast<float>(cm.cost[i]));
    }
  }
  const Costmap back = io::ReadCostmap(files.yaml);
  EXPECT_EQ(back.width, 3);
  EXPECT_TRUE(back.is_lethal(3));
  EXPECT_FLOAT_EQ(back.cost[0], 3.7f);
}

TEST(Costmap, ReadingABadNpyNamesTheFile) {
  const std::string dir = test::TempDir("costmap_badnpy");
  std::ofstream(dir + "/x.npy") << "not numpy at all";
  EXPECT_NE(test::ErrorOf([&] { io::ReadCostmap(dir + "/x.npy"); }).find("x.npy: not a .npy"),
            std::string::npos);
  // A valid file cut short: its size no longer matches its shape.
  const FeatureMap m = test::CharMap({"g.m", "#.g"});
  const auto files = io::WriteCostmap(MakeCostmap(m, {0, 0, 1}), dir + "/c");
  std::ifstream in(files.npy, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(dir + "/cut.npy", std::ios::binary) << bytes.substr(0, bytes.size() - 4);
  EXPECT_NE(test::ErrorOf([&] { io::ReadCostmap(dir + "/cut.npy"); }).find("does not match"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { io::ReadCostmap(dir + "/none.npy"); }).find("cannot open"),
            std::string::npos);
}

}  // namespace rabrl

namespace rabrl {

TEST(Costmap, UncertainTerrainPolicies) {
  const FeatureMap m = test::CharMap({"gm.#", "mm.g"});
  const Costmap base = MakeCostmap(m, {-1.0, -2.0, 1.0});
  const std::vector<bool> mud = {false, true, false};
  UncertainPolicy p;
  std::string err;
  ASSERT_TRUE(ParseUncertainPolicy("lowest", &p, &err));
  Costmap c = base;
  ApplyUncertainPolicy(m, mud, p, &c);
  EXPECT_EQ(c.cost, base.cost);
  ASSERT_TRUE(ParseUncertainPolicy("lethal", &p, &err));
  c = base;
  ApplyUncertainPolicy(m, mud, p, &c);
  for (int i = 0; i < m.num_cells(); ++i) {
    const bool is_mud = !m.is_obstacle(i) && m.feature(1, i) == 1.0f;
    if (is_mud || m.is_obstacle(i)) {
      EXPECT_TRUE(c.is_lethal(i)) << i;
    } else {
      EXPECT_EQ(c.cost[i], base.cost[i]) << i;
    }
  }
  ASSERT_TRUE(ParseUncertainPolicy("inflate:3.5", &p, &err));
  c = base;
  ApplyUncertainPolicy(m, mud, p, &c);
  for (int i = 0; i < m.num_cells(); ++i) {
    if (!m.is_obstacle(i)) {
      EXPECT_EQ(c.cost[i], m.feature(1, i) == 1.0f ? 3.5 * base.cost[i] : base.cost[i]) << i;
    }
  }
  for (const char* bad : {"inflate:0.5", "inflate:", "inflate:2x", "lethally", ""})
    EXPECT_FALSE(ParseUncertainPolicy(bad, &p, &err)) << bad;
  // Every free cell uncertain and lethal: nothing left to plan on.
  ASSERT_TRUE(ParseUncertainPolicy("lethal", &p, &err));
  c = base;
  EXPECT_NE(test::ErrorOf([&] {
              ApplyUncertainPolicy(m, {true, true, true}, p, &c);
            }).find("no free cell"),
            std::string::npos);
}

}  // namespace rabrl
