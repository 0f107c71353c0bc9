// The planner against published answers: the MovingAI benchmark scenarios (optimal lengths
// computed by the benchmark's authors, 8-connected, sqrt 2 diagonals, no corner cutting).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "rabrl/io.h"
#include "rabrl/planner.h"

namespace rabrl {

class MovingAi : public ::testing::TestWithParam<std::string> {};

TEST_P(MovingAi, EveryKthScenarioOfEveryBucketIsOptimal) {
  const std::string base = std::string(RABRL_DATA_DIR) + "/movingai/" + GetParam();
  const FeatureMap map = io::ReadMap(base);
  const Costmap cm = UniformCostmap(map);
  AStarPlanner planner(cm);
  std::ifstream in(base + ".scen");
  ASSERT_TRUE(in) << base << ".scen";
  std::string line;
  std::getline(in, line);
  ASSERT_EQ(line.rfind("version", 0), 0u);
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  // About 250 scenarios per map, spread over every bucket (maze buckets have long paths).
  const int k = std::max<int>(1, static_cast<int>(rows.size()) / 250);
  std::map<int, int> seen;
  int checked = 0;
  for (const std::string& line : rows) {
    std::istringstream ls(line);
    int bucket, w, h, sx, sy, gx, gy;
    std::string name;
    double optimal;
    ASSERT_TRUE(ls >> bucket >> name >> w >> h >> sx >> sy >> gx >> gy >> optimal) << line;
    if (seen[bucket]++ % k != 0) continue;
    const PlanResult p = planner.Plan({sx, sy}, {gx, gy});
    EXPECT_NEAR(p.length, optimal, 1e-6 * std::max(1.0, optimal)) << line;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

INSTANTIATE_TEST_SUITE_P(Maps, MovingAi,
                         ::testing::Values("London_0_512.map", "random512-10-1.map",
                                           "maze512-8-6.map", "8room_004.map"),
                         [](const auto& info) {
                           std::string n = info.param.substr(0, info.param.find('.'));
                           for (auto& c : n)
                             if (!isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

}  // namespace rabrl
