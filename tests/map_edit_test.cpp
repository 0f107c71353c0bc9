// Map edits: crop to a world rectangle, mask, class remapping, resolution; `rabrl crop` and
// `learn --region` end to end.
#include "rabrl/map_edit.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "rabrl/io.h"
#include "test_util.h"

namespace rabrl {
namespace {

// 4 x 3 cells of 1 m (CharMap: '.' asphalt, 'g' grass, 'm' mud, '#' building), origin (0, 0):
// row 0 (top) spans y in [2, 3].
const std::vector<std::string> kRows = {"g.m#", "..mm", "gg.."};

TEST(MapEdit, CropKeepsTheCellsWhoseCentresAreInside) {
  const FeatureMap m = test::CharMap(kRows);
  // x in [0.9, 3.1] holds centres 1.5, 2.5; y in [0.2, 1.6] holds centres 0.5 and 1.5 (rows 2, 1).
  const FeatureMap c = CropMap(m, 3.1, 1.6, 0.9, 0.2);  // corners in either order
  ASSERT_EQ(c.width(), 2);
  ASSERT_EQ(c.height(), 2);
  EXPECT_DOUBLE_EQ(c.origin().x, 1.0);
  EXPECT_DOUBLE_EQ(c.origin().y, 0.0);
  // Top row of the crop = row 1 of the map, columns 1..2: '.', 'm'; bottom = row 2: 'g', '.'.
  EXPECT_EQ(c.classes()[c.label(c.index(0, 0))].name, "asphalt");
  EXPECT_EQ(c.classes()[c.label(c.index(1, 0))].name, "mud");
  EXPECT_EQ(c.classes()[c.label(c.index(0, 1))].name, "grass");
  // World positions agree: the crop's cell (1, 0) is the map's cell (2, 1).
  const auto a = c.cell_to_world({1, 0}), b = m.cell_to_world({2, 1});
  EXPECT_DOUBLE_EQ(a[0], b[0]);
  EXPECT_DOUBLE_EQ(a[1], b[1]);
  EXPECT_NE(test::ErrorOf([&] { CropMap(m, 10, 10, 12, 12); }).find("holds no cell centre"),
            std::string::npos);
  // A layered map crops the same way.
  FeatureMap layers(4, 3, 1.0, {}, {"slope"});
  layers.set_feature(0, layers.index(2, 1), 0.75f);
  layers.set_obstacle(layers.index(1, 2), true);
  const FeatureMap lc = CropMap(layers, 0.9, 0.2, 3.1, 1.6);
  EXPECT_FLOAT_EQ(lc.feature(0, lc.index(1, 0)), 0.75f);
  EXPECT_TRUE(lc.is_obstacle(lc.index(0, 1)));
}

TEST(MapEdit, MaskRemapResolution) {
  const FeatureMap m = test::CharMap(kRows);
  std::vector<bool> keep(12, true);
  keep[m.index(0, 0)] = false;
  const FeatureMap masked = MaskMap(m, keep);
  EXPECT_TRUE(masked.is_obstacle(masked.index(0, 0)));
  EXPECT_EQ(masked.classes()[masked.label(0)].name, "outside_region");
  EXPECT_EQ(masked.num_free_cells(), m.num_free_cells() - 1);
  // mud -> obstacle; grass -> asphalt (grass leaves the classes).
  const FeatureMap r = RemapClasses(m, {{"mud", "obstacle"}, {"grass", "asphalt"}});
  EXPECT_EQ(r.class_index("grass"), -1);
  EXPECT_TRUE(r.is_obstacle(r.index(2, 0)));
  EXPECT_EQ(r.classes()[r.label(r.index(0, 0))].name, "asphalt");
  EXPECT_EQ(r.feature_names(), std::vector<std::string>({"asphalt"}));
  EXPECT_NE(test::ErrorOf([&] {
              RemapClasses(m, {{"sand", "obstacle"}});
            }).find("no class 'sand'"),
            std::string::npos);
  const FeatureMap half = WithResolution(m, 0.5);
  EXPECT_DOUBLE_EQ(half.resolution(), 0.5);
  EXPECT_EQ(half.label(5), m.label(5));
}

TEST(MapEdit, CropCommandAndLearnRegion) {
  const std::string dir = test::TempDir("map_edit");
  std::string out;
  // MovingAI characters name the classes; the resolution applies first.
  const std::string wc3 =
      std::string(RABRL_SOURCE_DIR) + "/tests/data/movingai/wc3/battleground.map";
  ASSERT_EQ(
      test::Run(std::string(RABRL_BINARY) + " crop --map " + wc3 +
                    " --resolution 0.5 --remap W=obstacle,S=. --region 100,100,200,150 --out " +
                    dir + "/bg",
                &out),
      0)
      << out;
  const FeatureMap bg = io::ReadMap(dir + "/bg.yaml");
  EXPECT_EQ(bg.width(), 200);
  EXPECT_EQ(bg.height(), 100);
  EXPECT_EQ(bg.feature_names(), std::vector<std::string>({"ground"}));
  // Bad edits: one line naming the option or file.
  io::WritePng(dir + "/mask.png", io::Image{3, 2, 1, std::vector<unsigned char>(6, 255)});
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--mask " + dir + "/mask.png", "mask.png: the mask is 3 x 2 pixels, the map 512 x 512"},
           {"--remap W", "--remap: 'W' is not from=to"},
           {"--remap W=sand", "no class 'sand'"},
           {"--region 1,2,3", "--region must be x0,y0,x1,y1"}}) {
    EXPECT_NE(test::Run(std::string(RABRL_BINARY) + " crop --map " + wc3 + " " + args + " --out " +
                            dir + "/bad",
                        &out),
              0)
        << args;
    EXPECT_NE(out.find(needle), std::string::npos) << args << ": " << out;
  }
  // learn --region: a training region without the mud block (x >= 12.5 m, y <= 5 m on the small
  // example) leaves mud unseen.
  const std::string map = std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml";
  const std::string demos = std::string(RABRL_SOURCE_DIR) + "/examples/small/demos.csv";
  std::ofstream(dir + "/d.csv") << "demo,x,y\na,0.75,7.75\na,5,8.25\na,9.75,8.0\n";
  ASSERT_EQ(test::Run(std::string(RABRL_BINARY) + " --quiet learn --map " + map + " --demos " +
                          dir + "/d.csv --region 0,5.5,11,15 --out " + dir + "/m",
                      &out),
            0)
      << out;
  const auto j = nlohmann::json::parse(std::ifstream(dir + "/m/model.json"));
  EXPECT_FALSE(j["per_feature"]["mud"]["seen"].get<bool>());
  EXPECT_TRUE(j["per_feature"]["grass"]["seen"].get<bool>());
  // A demonstration outside the region is an error naming it.
  EXPECT_NE(test::Run(std::string(RABRL_BINARY) + " --quiet learn --map " + map + " --demos " +
                          demos + " --region 0,5.5,11,15 --out " + dir + "/x",
                      &out),
            0);
  EXPECT_NE(out.find("demos.csv"), std::string::npos) << out;
}

}  // namespace
}  // namespace rabrl
