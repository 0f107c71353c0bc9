// rabrl_node on a ROS master on localhost: the costmap it publishes for the small example's
// semantic grid equals `rabrl costmap`'s PGM bit for bit (rows flipped: OccupancyGrid rows start
// at the bottom), its uncertainty map the entropy map, and a parameter changed at run time (the
// risk) with a reload gives `rabrl costmap --risk`'s map.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "rabrl/io.h"
#include "ros_node_helper.h"
#include "test_util.h"

namespace rabrl {
namespace {

std::vector<std::int8_t> PgmAsGrid(const std::string& path, int w, int h) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string header = "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  std::vector<std::int8_t> out(static_cast<std::size_t>(w) * h);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      out[static_cast<std::size_t>(r) * w + c] = static_cast<std::int8_t>(
          bytes[header.size() + static_cast<std::size_t>(h - 1 - r) * w + c]);
  return out;
}

TEST(RosNode, PublishesTheCostmapOfASemanticGrid) {
  const std::string dir = test::TempDir("ros_node");
  const std::string bin = RABRL_BINARY,
                    map_path = std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml";
  const std::string demos = std::string(RABRL_SOURCE_DIR) + "/examples/small/demos.csv";
  ASSERT_EQ(test::Run(bin + " --quiet learn --map " + map_path + " --demos " + demos + " --out " +
                      dir + "/m"),
            0);
  ASSERT_EQ(test::Run(bin + " costmap --map " + map_path + " --model " + dir +
                      "/m/model.json --out " + dir + "/c"),
            0);
  ASSERT_EQ(test::Run(bin + " costmap --map " + map_path + " --model " + dir +
                      "/m/model.json --risk cvar:0.9 --out " + dir + "/v"),
            0);
  ASSERT_EQ(test::Run(bin + " uncertainty --map " + map_path + " --model " + dir +
                      "/m/model.json --out " + dir + "/u"),
            0);
  // A master of our own on localhost, and the node.
  const int port = 20000 + static_cast<int>(getpid() % 20000);
  const std::string uri = "http://127.0.0.1:" + std::to_string(port);
  setenv("ROS_MASTER_URI", uri.c_str(), 1);
  setenv("ROS_HOSTNAME", "127.0.0.1", 1);
  setenv("ROS_HOME", dir.c_str(), 1);
  setenv("ROS_LOG_DIR", dir.c_str(), 1);
  ASSERT_EQ(std::system((std::string(RABRL_ROSMASTER) + " --core -p " + std::to_string(port) +
                         " > " + dir + "/master.log 2>&1 & echo $! > " + dir + "/master.pid")
                            .c_str()),
            0);
  struct Kill {
    std::string dir;
    ~Kill() {
      for (const char* f : {"/node.pid", "/master.pid"})
        std::system(("kill $(cat " + dir + f + ") 2>/dev/null").c_str());
    }
  } kill{dir};
  ASSERT_TRUE(test::WaitForMaster(20.0)) << "no master on " << uri;
  ASSERT_EQ(std::system((std::string(RABRL_NODE) + " __name:=rabrl_node > " + dir +
                         "/node.log 2>&1 & echo $! > " + dir + "/node.pid")
                            .c_str()),
            0);
  const FeatureMap map = io::ReadMap(map_path);
  test::NodeGrid g;
  g.width = map.width();
  g.height = map.height();
  g.resolution = map.resolution();
  g.data.resize(map.num_cells());
  for (int r = 0; r < g.height; ++r)
    for (int c = 0; c < g.width; ++c)
      g.data[static_cast<std::size_t>(r) * g.width + c] =
          static_cast<std::int8_t>(map.label(map.index(c, g.height - 1 - r)));
  std::vector<std::int8_t> cost, unc;
  std::string error;
  const std::vector<std::pair<std::string, std::string>> params = {
      {"/rabrl_node/model", dir + "/m/model.json"},
      {"/rabrl_node/legend", "grass,mud,asphalt,building:obstacle"},
      {"/rabrl_node/risk", "rabrl"}};
  ASSERT_TRUE(test::ExchangeWithNode(g, params, false, 30.0, &cost, &unc, &error)) << error;
  EXPECT_EQ(cost, PgmAsGrid(dir + "/c.pgm", g.width, g.height));
  // The uncertainty map: 1 + 98 H of each cell's class, 100 on obstacles.
  const Costmap h = io::ReadCostmap(dir + "/u_entropy.npy");
  ASSERT_EQ(unc.size(), h.cost.size());
  for (int r = 0; r < g.height; ++r)
    for (int c = 0; c < g.width; ++c) {
      const double v = h.cost[(g.height - 1 - r) * g.width + c];
      const int want = std::isinf(v) ? 100 : 1 + static_cast<int>(std::lround(98.0 * v));
      EXPECT_NEAR(unc[static_cast<std::size_t>(r) * g.width + c], want, 1) << c << "," << r;
    }
  // The risk changed at run time: a reload publishes the CVaR costmap.
  ASSERT_TRUE(test::ExchangeWithNode(g, {{"/rabrl_node/risk", "cvar:0.9"}}, true, 30.0, &cost, &unc,
                                     &error))
      << error;
  EXPECT_EQ(cost, PgmAsGrid(dir + "/v.pgm", g.width, g.height));
  EXPECT_NE(PgmAsGrid(dir + "/v.pgm", g.width, g.height),
            PgmAsGrid(dir + "/c.pgm", g.width, g.height));
}

}  // namespace
}  // namespace rabrl
