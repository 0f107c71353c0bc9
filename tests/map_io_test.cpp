#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "rabrl/error.h"
#include "rabrl/io.h"
#include "test_util.h"

namespace rabrl {
namespace {

void WriteFile(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

using test::ErrorOf;

}  // namespace

TEST(MapIo, LabelMapRoundTrip) {
  const std::string dir = test::TempDir("map_roundtrip");
  FeatureMap m = test::CharMap({"gg.#", "m...", "...."}, 0.25);
  io::WriteMap(m, dir + "/world");
  const FeatureMap r = io::ReadMap(dir + "/world.yaml");
  ASSERT_EQ(r.width(), 4);
  ASSERT_EQ(r.height(), 3);
  EXPECT_DOUBLE_EQ(r.resolution(), 0.25);
  EXPECT_EQ(r.feature_names(), m.feature_names());
  for (int i = 0; i < m.num_cells(); ++i) {
    EXPECT_EQ(r.label(i), m.label(i));
    EXPECT_EQ(r.is_obstacle(i), m.is_obstacle(i));
  }
}

TEST(MapIo, LayeredMapRoundTrip) {
  const std::string dir = test::TempDir("map_layers");
  FeatureMap m(3, 2, 0.5, {1.0, 2.0, 0.0}, {"grass", "slope"});
  m.set_feature(0, 0, 1.0f);
  m.set_feature(1, 1, 128 / 255.0f);
  m.set_obstacle(5, true);
  io::WriteMap(m, dir + "/layered");
  const FeatureMap r = io::ReadMap(dir + "/layered.yaml");
  EXPECT_EQ(r.feature_names(), m.feature_names());
  EXPECT_FLOAT_EQ(r.feature(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(r.feature(1, 1), 128 / 255.0f);
  EXPECT_TRUE(r.is_obstacle(5));
  EXPECT_FALSE(r.is_obstacle(4));
  EXPECT_DOUBLE_EQ(r.origin().x, 1.0);
}

TEST(MapIo, LayerImagesMustAgreeInSize) {
  const std::string dir = test::TempDir("map_layer_sizes");
  io::WriteMap(FeatureMap(3, 2, 1.0, {}, {"a"}), dir + "/small");
  io::WriteMap(FeatureMap(4, 2, 1.0, {}, {"b"}), dir + "/wide");
  WriteFile(dir + "/m.yaml",
            "resolution: 1\norigin: [0, 0, 0]\nlayers:\n  - {name: a, image: small_a.png}\n"
            "  - {name: b, image: wide_b.png}\n");
  EXPECT_NE(ErrorOf([&] { io::ReadMap(dir + "/m.yaml"); }).find("wide_b.png: layer image size"),
            std::string::npos);
  WriteFile(dir + "/o.yaml",
            "resolution: 1\norigin: [0, 0, 0]\nlayers:\n  - {name: a, image: small_a.png}\n"
            "obstacles: wide_obstacles.png\n");
  EXPECT_NE(ErrorOf([&] { io::ReadMap(dir + "/o.yaml"); }).find("obstacle image size"),
            std::string::npos);
}

TEST(MapIo, UnknownColourNamesFileAndPixel) {
  const std::string dir = test::TempDir("map_badcolor");
  io::WriteMap(test::CharMap({"g.", ".."}), dir + "/m");
  // Rewrite the YAML without the grass class: pixel (0,0) is now an unknown colour.
  WriteFile(dir + "/m.yaml",
            "image: m.png\nresolution: 1\norigin: [0, 0, 0]\nclasses:\n"
            "  - {name: mud, color: [139, 69, 19]}\n  - {name: asphalt, color: [128, 128, 128]}\n");
  const std::string e = ErrorOf([&] { io::ReadMap(dir + "/m.yaml"); });
  EXPECT_NE(e.find("m.png"), std::string::npos) << e;
  EXPECT_NE(e.find("x 0, y 0"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 128, 0]"), std::string::npos) << e;
}

TEST(MapIo, MalformedYamlNamesLine) {
  const std::string dir = test::TempDir("map_badyaml");
  WriteFile(dir + "/bad.yaml", "image: m.png\nresolution: [1\norigin: [0, 0, 0]\n");
  const std::string e = ErrorOf([&] { io::ReadMap(dir + "/bad.yaml"); });
  EXPECT_NE(e.find("bad.yaml:"), std::string::npos) << e;
  WriteFile(dir + "/noorigin.yaml", "image: m.png\nresolution: 1\nclasses: []\n");
  EXPECT_NE(ErrorOf([&] { io::ReadMap(dir + "/noorigin.yaml"); }).find("origin"),
            std::string::npos);
  WriteFile(dir + "/yaw.yaml", "image: m.png\nresolution: 1\norigin: [0, 0, 1.5]\n");
  EXPECT_NE(ErrorOf([&] { io::ReadMap(dir + "/yaw.yaml"); }).find("yaw"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { io::ReadMap(dir + "/missing.yaml"); }).find("cannot open"),
            std::string::npos);
}

TEST(MapIo, RugdLegend) {
  const std::string dir = test::TempDir("map_rugd");
  io::WriteMap(test::CharMap({"g.", "#m"}), dir + "/m");
  WriteFile(dir + "/legend.txt",
            "# id name R G B\n1 grass 0 128 0\n2 mud 139 69 19\n3 asphalt 128 128 128\n"
            "4 building 0 0 0\n");
  WriteFile(dir + "/m.yaml",
            "image: m.png\nresolution: 1\norigin: [0, 0, 0]\nlegend: legend.txt\n"
            "obstacle_classes: [building]\n");
  const FeatureMap r = io::ReadMap(dir + "/m.yaml");
  EXPECT_EQ(r.num_features(), 3);
  EXPECT_TRUE(r.is_obstacle(r.index(0, 1)));
  EXPECT_EQ(r.label(r.index(1, 1)), r.class_index("mud"));
  WriteFile(dir + "/m2.yaml",
            "image: m.png\nresolution: 1\norigin: [0, 0, 0]\nlegend: legend.txt\n"
            "obstacle_classes: [wall]\n");
  const std::string e = ErrorOf([&] { io::ReadMap(dir + "/m2.yaml"); });
  EXPECT_NE(e.find("m2.yaml:5"), std::string::npos) << e;
  EXPECT_NE(e.find("'wall' is not in the legend"), std::string::npos) << e;
  WriteFile(dir + "/bad.txt", "1 grass 0 128\n");
  EXPECT_NE(ErrorOf([&] { io::ReadColorLegend(dir + "/bad.txt"); }).find("bad.txt:1"),
            std::string::npos);
}

TEST(MapIo, MovingAiMap) {
  const FeatureMap m = io::ReadMap(std::string(RABRL_DATA_DIR) + "/movingai/London_0_512.map");
  EXPECT_EQ(m.width(), 512);
  EXPECT_EQ(m.height(), 512);
  // Counted independently from the file: 196550 '.' and 65594 '@'.
  EXPECT_EQ(m.num_free_cells(), 196550);
  EXPECT_EQ(m.feature_names(), (std::vector<std::string>{"ground", "swamp", "water"}));
  const std::string dir = test::TempDir("movingai_bad");
  WriteFile(dir + "/bad.map", "type octile\nheight 2\nwidth 2\nmap\n..\n.X\n");
  EXPECT_NE(ErrorOf([&] { io::ReadMap(dir + "/bad.map"); }).find("bad.map:6"), std::string::npos);
}

}  // namespace rabrl
