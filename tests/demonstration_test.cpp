#include "rabrl/demonstration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>

#include "rabrl/error.h"
#include "rabrl/io.h"
#include "test_util.h"

namespace rabrl {
namespace {

using test::ErrorOf;

std::string Csv(const std::string& name, const std::string& text) {
  const std::string dir = test::TempDir("demo_" + name);
  std::ofstream(dir + "/d.csv") << text;
  return dir + "/d.csv";
}

}  // namespace

// Map rows (row 0 = top); resolution 1, origin 0, so cell (col,row) has centre
// (col + 0.5, H - 1 - row + 0.5).
const std::vector<std::string> kRows = {"......", "..##..", "......", "......"};

TEST(Demonstration, MergesAndFillsGaps) {
  const FeatureMap m = test::CharMap(kRows);
  // Two poses in cell (0,3), then a jump to (5,3): filled along the bottom row.
  const auto d = io::ReadDemonstrations(Csv("fill", "x,y,t\n0.2,0.5,0\n0.7,0.5,1\n5.5,0.5,2\n"), m);
  ASSERT_EQ(d.size(), 1u);
  ASSERT_EQ(d[0].cells.size(), 6u);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(d[0].cells[k], m.index(k, 3));
  EXPECT_TRUE(IsValidPath(m, d[0].cells));
}

TEST(Demonstration, GroupedByGoalInTheOrderOfFirstAppearance) {
  // Only the cells' ends matter here: goals 7, 3, 7, 9, 3 (linear cells).
  const std::vector<Demonstration> demos = {
      {"a", {1, 7}}, {"b", {2, 3}}, {"c", {4, 7}}, {"d", {5, 9}}, {"e", {6, 3}}};
  EXPECT_EQ(DemonstrationsByGoal(demos), (std::vector<std::vector<int>>{{0, 2}, {1, 4}, {3}}));
  EXPECT_TRUE(DemonstrationsByGoal({}).empty());
}

TEST(Demonstration, DiagonalGapNeverCutsACorner) {
  const FeatureMap m = test::CharMap(kRows);
  // Cells (0,2) -> (5,2) -> (5,3): a long gap along row 2, then one step down.
  std::vector<Pose> poses = {{0.5, 1.5, "p1"}, {5.5, 1.5, "p2"}, {5.5, 0.5, "p3"}};
  const Demonstration d = MakeDemonstration(m, poses, "x");
  EXPECT_TRUE(IsValidPath(m, d.cells));
  EXPECT_EQ(d.cells.size(), 7u);
  EXPECT_EQ(m.cell(d.start()), (Cell{0, 2}));
  EXPECT_EQ(m.cell(d.goal()), (Cell{5, 3}));
  // (1,1) -> (2,2) diagonally would cut the corner of the building at (2,1): the path must
  // detour through the free orthogonal neighbour (1,2).
  const Demonstration c = MakeDemonstration(m, {{1.5, 2.5, "a"}, {2.5, 1.5, "b"}}, "corner");
  ASSERT_EQ(c.cells.size(), 3u);
  EXPECT_EQ(m.cell(c.cells[1]), (Cell{1, 2}));
  EXPECT_TRUE(IsValidPath(m, c.cells));
}

TEST(Demonstration, SeveralDemosByColumn) {
  const FeatureMap m = test::CharMap(kRows);
  const auto d = io::ReadDemonstrations(
      Csv("multi", "demo,x,y\nb,0.5,0.5\na,0.5,3.5\nb,2.5,0.5\na,0.5,1.5\n"), m);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].name, "b");
  EXPECT_EQ(d[1].name, "a");
  EXPECT_EQ(d[1].cells.size(), 3u);
}

TEST(Demonstration, ErrorsNameFileAndLine) {
  const FeatureMap m = test::CharMap(kRows);
  auto err = [&](const std::string& name, const std::string& text) {
    return ErrorOf([&] { io::ReadDemonstrations(Csv(name, text), m); });
  };
  std::string e = err("off", "x,y\n0.5,0.5\n9.5,0.5\n");
  EXPECT_NE(e.find("d.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("outside the map"), std::string::npos) << e;
  e = err("obst", "x,y\n0.5,0.5\n2.5,2.5\n");
  EXPECT_NE(e.find("d.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("obstacle"), std::string::npos) << e;
  // Through the wall: the straight line from (2,0) to (2,3) crosses the building at (2,1).
  e = err("wall", "x,y\n2.5,3.5\n2.5,0.5\n");
  EXPECT_NE(e.find("d.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("crossing an obstacle"), std::string::npos) << e;
  e = err("one", "x,y\n0.5,0.5\n0.6,0.6\n");
  EXPECT_NE(e.find("fewer than two"), std::string::npos) << e;
  e = err("nan", "x,y\n0.5,0.5\nnan,0.5\n");
  EXPECT_NE(e.find("d.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("finite"), std::string::npos) << e;
  e = err("text", "x,y\n0.5,abc\n");
  EXPECT_NE(e.find("d.csv:2"), std::string::npos) << e;
  e = err("header", "a,b\n0.5,0.5\n");
  EXPECT_NE(e.find("x and y"), std::string::npos) << e;
  e = err("fields", "x,y\n0.5\n");
  EXPECT_NE(e.find("d.csv:2"), std::string::npos) << e;
  e = err("loop", "x,y\n0.5,0.5\n1.5,0.5\n0.5,0.5\n");
  EXPECT_NE(e.find("ends in the cell it starts"), std::string::npos) << e;
}

TEST(Demonstration, PathsWriteBackAndReadBack) {
  const FeatureMap m = test::CharMap(kRows, 0.5);
  const Demonstration d = MakeDemonstration(m, {{0.25, 0.25, "a"}, {2.75, 0.75, "b"}}, "p");
  const std::string dir = test::TempDir("demo_write");
  io::WritePaths(dir + "/p.csv", m, {d});
  const auto r = io::ReadPaths(dir + "/p.csv", m);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].cells, d.cells);
  EXPECT_NEAR(PathLength(m, d.cells), 0.5 * (4 + std::sqrt(2.0)), 1e-12);
}

}  // namespace rabrl
