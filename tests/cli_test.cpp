// The command line end to end: outputs, one-line errors with a non-zero exit, no partial files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "rabrl/io.h"
#include "rabrl/robot_model.h"
#include "test_util.h"

namespace rabrl {
namespace {
const std::string kBin = RABRL_BINARY;
const std::string kMap = std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml";
const std::string kDemos = std::string(RABRL_SOURCE_DIR) + "/examples/small/demos.csv";

int Rabrl(const std::string& args, std::string* out) { return test::Run(kBin + " " + args, out); }

void ExpectOneLineError(const std::string& args, const std::string& needle) {
  std::string out;
  EXPECT_NE(Rabrl(args + " --quiet", &out), 0) << args;
  EXPECT_NE(out.find(needle), std::string::npos) << args << "\n" << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
}
}  // namespace

TEST(Cli, HelpForEveryCommand) {
  for (const char* c : {"info", "costmap", "uncertainty", "plan", "primitives", "plot", "demos",
                        "evaluate", "likelihood", "learn", "reproduce"}) {
    std::string out;
    EXPECT_EQ(Rabrl(std::string(c) + " --help", &out), 0) << c;
    EXPECT_NE(out.find("--"), std::string::npos) << c;
  }
}

// `rabrl primitives` writes a file `plan --planner lattice` reads; the pose path it writes is a
// path `evaluate` reads; a yaw selects the lattice; bad primitives give one line.
TEST(Cli, PrimitivesAndLatticePlan) {
  const std::string dir = test::TempDir("cli_lattice");
  std::string out;
  ASSERT_EQ(
      Rabrl("primitives --turning-radius 1.5 --resolution 0.5 --out " + dir + "/p.json", &out), 0)
      << out;
  EXPECT_NE(out.find("headings: 16"), std::string::npos);
  const auto set = io::ReadPrimitives(dir + "/p.json");
  EXPECT_DOUBLE_EQ(set.turning_radius, 1.5);
  const std::string plan = "plan --map " + kMap + " --weights grass=-0.5,mud=-1,asphalt=1 ";
  ASSERT_EQ(Rabrl(plan + "--start 1,1,0 --goal 19,14,1.5708 --primitives " + dir +
                      "/p.json --out " + dir + "/path.csv",
                  &out),
            0)
      << out;
  EXPECT_NE(out.find("planner: lattice"), std::string::npos) << out;
  std::ifstream csv(dir + "/path.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "demo,step,x,y,yaw");
  ASSERT_EQ(Rabrl("evaluate --map " + kMap + " --path " + dir + "/path.csv --danger mud", &out), 0)
      << out;
  // Without a yaw the grid planner runs, unless --planner lattice.
  ASSERT_EQ(Rabrl(plan + "--start 1,1 --goal 19,14", &out), 0) << out;
  EXPECT_EQ(out.find("planner: lattice"), std::string::npos);
  ASSERT_EQ(Rabrl(plan + "--start 1,1 --goal 19,14 --planner lattice", &out), 0) << out;
  EXPECT_NE(out.find("planner: lattice"), std::string::npos);
  std::ofstream(dir + "/bad.json") << "{\"lattice_metadata\": {}}";
  ExpectOneLineError(plan + "--start 1,1,0 --goal 19,14,0 --primitives " + dir + "/bad.json",
                     "bad.json: lattice_metadata: missing");
  ExpectOneLineError(plan + "--start 1,1,0 --goal 19,14,0 --turn-penalty 0.5",
                     "--turn-penalty must be a number >= 1");
  ExpectOneLineError(
      "primitives --turning-radius 1 --resolution 0.5 --headings 12 --out " + dir + "/x.json",
      "--headings must be a multiple of 8");
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.json"));
}

// `plan --reverse`: a goal 3 m straight behind the start, the same heading, on free ground. The
// shortest Reeds-Shepp path is the straight line backwards (3 m), and the lattice has it (its
// heading-0 straight is one cell): so the plan is exactly 3 m. Forward only it must turn round.
TEST(Cli, ReversePlanDrivesStraightBack) {
  std::string out;
  const std::string plan = "plan --map " + kMap + " --start 6.25,1.25,0 --goal 3.25,1.25,0 ";
  ASSERT_EQ(Rabrl(plan + "--reverse", &out), 0) << out;
  EXPECT_NE(out.find("length_m: 3.000000"), std::string::npos) << out;
  ASSERT_EQ(Rabrl(plan, &out), 0) << out;
  const std::size_t at = out.find("length_m: ");
  ASSERT_NE(at, std::string::npos) << out;
  EXPECT_GT(std::stod(out.substr(at + 10)), 3.0 + 2.0) << out;
}

// `rabrl plot`: the map's class colours are in the picture (a map alone), costmaps and paths
// draw, and bad inputs give one line without a file.
TEST(Cli, PlotDrawsTheMapAndCostmaps) {
  const std::string dir = test::TempDir("cli_plot");
  std::string out;
  ASSERT_EQ(Rabrl("plot --map " + kMap + " --demos " + kDemos + " --out " + dir + "/map.png", &out),
            0)
      << out;
  const io::Image img = io::ReadImage(dir + "/map.png");
  auto count = [&](int r, int g, int b) {
    long n = 0;
    for (std::size_t i = 0; i + 2 < img.pixels.size(); i += img.channels)
      n += img.pixels[i] == r && img.pixels[i + 1] == g && img.pixels[i + 2] == b;
    return n;
  };
  // The map's classes (map.yaml): grass (0, 128, 0), mud (139, 69, 19), asphalt (128, 128, 128).
  EXPECT_GT(count(0, 128, 0), 10000);
  EXPECT_GT(count(139, 69, 19), 1000);
  EXPECT_GT(count(128, 128, 128), 1000);
  ASSERT_EQ(
      Rabrl("costmap --map " + kMap + " --weights grass=-1,mud=-2,asphalt=1 --out " + dir + "/c",
            &out),
      0);
  ASSERT_EQ(Rabrl("plan --map " + kMap + " --costmap " + dir + "/c.yaml --start 1,1 --goal 19,14 " +
                      "--out " + dir + "/p.csv",
                  &out),
            0);
  ASSERT_EQ(Rabrl("plot --map " + kMap + " --costmap " + dir + "/c.yaml " + dir + "/c.npy --path " +
                      dir + "/p.csv --out " + dir + "/cost.png",
                  &out),
            0)
      << out;
  const io::Image two = io::ReadImage(dir + "/cost.png");
  EXPECT_GT(two.width, img.width);  // two panels
  // A colour bar is a column of pixels whose colour changes from row to row by small steps (a
  // gradient); cells are uniform squares, and text and lines change abruptly. The most small
  // changes in any column:
  auto gradient = [](const io::Image& im) {
    int most = 0;
    for (int x = 0; x < im.width; ++x) {
      int changes = 0;
      for (int y = 1; y < im.height; ++y) {
        const std::size_t a = (static_cast<std::size_t>(y) * im.width + x) * im.channels,
                          b = a - static_cast<std::size_t>(im.width) * im.channels;
        int step = 0;
        for (int k = 0; k < 3; ++k)
          step = std::max(step, std::abs(im.pixels[a + k] - im.pixels[b + k]));
        changes += step > 0 && step <= 6;
      }
      most = std::max(most, changes);
    }
    return most;
  };
  EXPECT_GT(gradient(two), 150);  // the costmaps' colour bar
  EXPECT_LT(gradient(img), 100);  // a map alone has none
  ExpectOneLineError("plot --map " + kMap + " --out " + dir + "/x.jpg", "the picture is a .png");
  const std::string other = std::string(RABRL_SOURCE_DIR) + "/tests/data/movingai/8room_004.map";
  ExpectOneLineError("plot --map " + other + " --costmap " + dir + "/c.npy --out " + dir + "/y.png",
                     "c.npy: costmap is 40 x 30 cells, the map 512 x 512");
  EXPECT_FALSE(std::filesystem::exists(dir + "/y.png"));
}

// plan --risk path-cvar:A: the path's CVaR is between the certified lower bound and what the
// printed path costs; the path file is a path evaluate reads.
TEST(Cli, FootprintCostsTheWorstTerrainUnderTheRobot) {
  // The small example at 0.5 m: a 0.75 m footprint covers the centres within 1.5 cells (the 3 x 3
  // block). Each cell's cost is the largest of the point robot's costs there, obstacles apart;
  // plan takes the option too.
  const std::string dir = test::TempDir("cli_footprint");
  const std::string args = "costmap --map " + kMap + " --weights grass=-1,mud=-2,asphalt=1 --out ";
  std::string out;
  ASSERT_EQ(Rabrl(args + dir + "/point", &out), 0) << out;
  ASSERT_EQ(Rabrl(args + dir + "/robot --footprint-radius 0.75", &out), 0) << out;
  const Costmap point = io::ReadCostmap(dir + "/point.npy");
  const Costmap robot = io::ReadCostmap(dir + "/robot.npy");
  int raised = 0;
  for (int row = 0; row < point.height; ++row)
    for (int col = 0; col < point.width; ++col) {
      const int i = point.index({col, row});
      if (point.is_lethal(i)) {
        EXPECT_TRUE(robot.is_lethal(i));
        continue;
      }
      double worst = point.cost[i];
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Cell c{col + dx, row + dy};
          if (point.contains(c) && !point.is_lethal(point.index(c)))
            worst = std::max(worst, point.cost[point.index(c)]);
        }
      EXPECT_EQ(robot.cost[i], worst) << col << "," << row;
      raised += robot.cost[i] > point.cost[i];
    }
  EXPECT_GT(raised, 0);
  ASSERT_EQ(Rabrl("plan --map " + kMap +
                      " --weights grass=-1,mud=-2,asphalt=1 --footprint-radius 0.75 --start "
                      "0.75,7.75 --goal 19.25,8.0 --out " +
                      dir + "/p.csv",
                  &out),
            0)
      << out;
  EXPECT_NE(Rabrl(args + dir + "/bad --footprint-radius -1", &out), 0);
}

TEST(Cli, PlanPathCvar) {
  const std::string dir = test::TempDir("cli_pathcvar");
  std::string out;
  ASSERT_EQ(
      Rabrl("--quiet learn --map " + kMap + " --demos " + kDemos + " --out " + dir + "/m", &out),
      0);
  ASSERT_EQ(Rabrl("plan --map " + kMap + " --model " + dir + "/m/model.json --risk path-cvar:0.9 " +
                      "--start 1,1 --goal 19,14 --out " + dir + "/p.csv",
                  &out),
            0)
      << out;
  auto value = [&](const std::string& key) {
    const auto at = out.find("\n" + key + ": ");
    EXPECT_NE(at, std::string::npos) << key;
    return std::stod(out.substr(at + key.size() + 3));
  };
  EXPECT_LE(value("lower_bound"), value("cvar") + 1e-9);
  EXPECT_LE(value("randomised_cvar"), value("cvar") + 1e-9);
  EXPECT_GE(value("randomised_cvar"), value("lower_bound") - 1e-9);
  const double cvar = value("cvar");
  ASSERT_EQ(Rabrl("evaluate --map " + kMap + " --path " + dir + "/p.csv --model " + dir +
                      "/m/model.json --danger mud",
                  &out),
            0)
      << out;
  // evaluate computes the path's CVaR its own way (the posterior table and the path's cells).
  EXPECT_NEAR(value("cost_cvar_0.9"), cvar, 1e-5);
  ExpectOneLineError("plan --map " + kMap + " --risk path-cvar:0.9 --start 1,1 --goal 19,14",
                     "--risk path-cvar:A needs --model");
}

// Batches: plan --pairs plans every pair on one costmap (a failing pair gets its error in
// `status`), its rows match single plans, and evaluate --csv writes one row per path.
TEST(Cli, PlanPairsAndEvaluateCsv) {
  const std::string dir = test::TempDir("cli_batch");
  std::ofstream(dir + "/pairs.csv") << "name,start_x,start_y,goal_x,goal_y\n"
                                       "a,1,1,19,14\nwall,1,1,5,12.5\nfar,1,1,100,100\n"
                                       "b,19,1,1,14\n";
  const std::string plan = "plan --map " + kMap + " --weights grass=-1,mud=-2,asphalt=1 ";
  std::string out;
  ASSERT_EQ(Rabrl(plan + "--pairs " + dir + "/pairs.csv --results " + dir + "/res.csv --out " +
                      dir + "/paths.csv",
                  &out),
            0)
      << out;
  EXPECT_NE(out.find("planned: 2"), std::string::npos) << out;
  std::ifstream res(dir + "/res.csv");
  std::vector<std::string> lines;
  for (std::string l; std::getline(res, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0].rfind("name,status,planner,length_m,cost,cells,expansions,fraction_", 0), 0u);
  EXPECT_NE(lines[2].find("is in an obstacle"), std::string::npos) << lines[2];
  EXPECT_NE(lines[3].find("outside the map"), std::string::npos) << lines[3];
  // Row a against a plan of its own.
  ASSERT_EQ(Rabrl(plan + "--start 1,1 --goal 19,14", &out), 0);
  const std::string length = out.substr(out.find("length_m: ") + 10, 9);
  EXPECT_EQ(lines[1].rfind("a,ok,grid," + length, 0), 0u) << lines[1] << " vs " << length;
  ASSERT_EQ(Rabrl("evaluate --map " + kMap + " --path " + dir + "/paths.csv --danger mud,grass " +
                      "--csv " + dir + "/ev.csv",
                  &out),
            0)
      << out;
  std::ifstream ev(dir + "/ev.csv");
  std::vector<std::string> rows;
  for (std::string l; std::getline(ev, l);) rows.push_back(l);
  ASSERT_EQ(rows.size(), 3u);  // header, a, b
  EXPECT_EQ(rows[0], "path,risk,risk_mud,risk_grass,length_m,cells");
  EXPECT_EQ(rows[1].rfind("a,", 0), 0u);
  EXPECT_EQ(rows[2].rfind("b,", 0), 0u);
  ExpectOneLineError(plan + "--pairs " + dir + "/pairs.csv", "--pairs needs --results");
}

TEST(Cli, LearnPlanEvaluate) {
  const std::string dir = test::TempDir("cli_learn");
  std::string out;
  ASSERT_EQ(
      Rabrl("learn --quiet --map " + kMap + " --demos " + kDemos + " --out " + dir + "/m", &out), 0)
      << out;
  const auto j = nlohmann::json::parse(std::ifstream(dir + "/m/model.json"));
  EXPECT_EQ(j["features"].size(), 3u);
  EXPECT_EQ(j["weights"].size(), 3u);
  EXPECT_TRUE(j["per_feature"].contains("mud"));
  std::ifstream csv(dir + "/m/posterior.csv");
  int lines = 0;
  for (std::string l; std::getline(csv, l);) ++lines;
  // Gauge seen-max, three seen features: 4^3 - 3^3 vectors have a seen weight at max W.
  EXPECT_EQ(lines, 1 + 64 - 27);
  ASSERT_EQ(Rabrl("costmap --map " + kMap + " --model " + dir + "/m/model.json --out " + dir + "/c",
                  &out),
            0)
      << out;
  for (const char* ext : {".yaml", ".pgm", ".npy", ".png"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/c" + ext));
  ASSERT_EQ(Rabrl("plan --map " + kMap + " --costmap " + dir +
                      "/c.yaml --start 1,1 --goal 19,14 --out " + dir + "/p.csv",
                  &out),
            0)
      << out;
  EXPECT_NE(out.find("length_m:"), std::string::npos);
  // Every figure says its unit (in the key or a YAML comment).
  EXPECT_NE(out.find("cost: "), std::string::npos) << out;
  EXPECT_NE(out.find("(costmap units; nats for a demonstrator at tau = 1)"), std::string::npos)
      << out;
  ASSERT_EQ(Rabrl("evaluate --map " + kMap + " --path " + dir + "/p.csv --danger mud", &out), 0)
      << out;
  EXPECT_NE(out.find("risk:"), std::string::npos);
  // Several classes; and the model's uncertain classes by default (mud: H = 1 in this model).
  ASSERT_EQ(Rabrl("evaluate --map " + kMap + " --path " + dir + "/p.csv --danger mud,grass", &out),
            0)
      << out;
  EXPECT_NE(out.find("risk_mud:"), std::string::npos) << out;
  EXPECT_NE(out.find("risk_grass:"), std::string::npos) << out;
  ASSERT_EQ(
      Rabrl("evaluate --map " + kMap + " --path " + dir + "/p.csv --model " + dir + "/m/model.json",
            &out),
      0)
      << out;
  EXPECT_NE(out.find("risk_mud:"), std::string::npos) << out;
  EXPECT_EQ(out.find("risk_asphalt:"), std::string::npos) << out;
  EXPECT_NE(Rabrl("evaluate --map " + kMap + " --path " + dir + "/p.csv", &out), 0);
  EXPECT_NE(out.find("--danger"), std::string::npos) << out;
  EXPECT_NE(Rabrl("evaluate --map " + kMap + " --path " + dir + "/p.csv --danger swamp", &out), 0);
  EXPECT_NE(out.find("swamp"), std::string::npos) << out;
  // plan --name names the path in the CSV.
  ASSERT_EQ(Rabrl("plan --map " + kMap + " --start 1,1 --goal 19,14 --name route7 --out " + dir +
                      "/q.csv",
                  &out),
            0);
  std::ifstream q(dir + "/q.csv");
  std::string header, row;
  std::getline(q, header);
  std::getline(q, row);
  EXPECT_EQ(row.substr(0, 7), "route7,") << row;
}

TEST(Cli, LikelihoodIsTheSameOnEveryThreadCount) {
  // The demonstrations are evaluated in parallel; the JSON is written in their order, the same
  // bytes for 1, 2 and 3 threads.
  std::string one, out;
  const std::string args = "likelihood --map " + kMap + " --demos " + kDemos +
                           " --weights grass=-1,mud=-0.5,asphalt=1 --threads ";
  ASSERT_EQ(Rabrl(args + "1", &one), 0) << one;
  EXPECT_NE(one.find("expected_feature_counts"), std::string::npos);
  for (const char* t : {"2", "3"}) {
    ASSERT_EQ(Rabrl(args + t, &out), 0) << out;
    EXPECT_EQ(out, one) << t;
  }
}

// Without --threads, a learn job that fits on 1 thread but not on 2 (a limit between the two
// estimates; OMP_NUM_THREADS=2 so that "every core" is 2 on any machine) runs on 1, says so, and
// writes what --threads 1 writes; with --threads 2 it is refused. The same for likelihood.
TEST(Cli, JobsRunOnFewerThreadsWhereAllWouldNotFit) {
  const std::string dir = test::TempDir("cli_fewer_threads");
  const FeatureMap map = io::ReadMap(kMap);
  const MotionGraphSize size = MotionGraph::SizeOf(map);
  const int orders = 2 * SolverOptions{}.max_orders;  // two goals, cost orders
  const double one = EstimateMemory(map, size, 1L << 40, orders, false, false, 1).total();
  const double two = EstimateMemory(map, size, 1L << 40, orders, false, false, 2).total();
  ASSERT_GT(two, one);
  char limit[64];
  std::snprintf(limit, sizeof limit, "%.17g", (one + two) / 2 / (1024.0 * 1024.0 * 1024.0));
  const std::string args = "learn --prior flat --map " + kMap + " --demos " + kDemos + " --out ";
  std::string out;
  ASSERT_EQ(test::Run("OMP_NUM_THREADS=2 " + kBin + " --memory-limit " + limit + " " + args + dir +
                          "/auto",
                      &out),
            0)
      << out;
  EXPECT_NE(out.find("learn: 1 thread instead of 2, the most that fit in memory"),
            std::string::npos)
      << out;
  ASSERT_EQ(Rabrl("--threads 1 " + args + dir + "/one", &out), 0) << out;
  auto bytes = [](const std::string& path) {
    std::ifstream f(path);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  EXPECT_FALSE(bytes(dir + "/one/posterior.csv").empty());
  EXPECT_EQ(bytes(dir + "/auto/posterior.csv"), bytes(dir + "/one/posterior.csv"));
  ExpectOneLineError(std::string("--threads 2 --memory-limit ") + limit + " " + args + dir + "/two",
                     "needs about");
  EXPECT_FALSE(std::filesystem::exists(dir + "/two"));
  // likelihood: the same, its threads at most its two demonstrations.
  const double one_l = EstimateMemory(map, size, 1, 2, true, true, 1).total();
  const double two_l = EstimateMemory(map, size, 1, 2, true, true, 2).total();
  ASSERT_GT(two_l, one_l);
  std::snprintf(limit, sizeof limit, "%.17g", (one_l + two_l) / 2 / (1024.0 * 1024.0 * 1024.0));
  const std::string lk =
      "likelihood --map " + kMap + " --demos " + kDemos + " --weights grass=0,mud=-1,asphalt=1";
  ASSERT_EQ(test::Run("OMP_NUM_THREADS=2 " + kBin + " --memory-limit " + limit + " " + lk, &out), 0)
      << out;
  EXPECT_NE(out.find("likelihood: 1 thread instead of 2"), std::string::npos) << out;
  ExpectOneLineError(std::string("--threads 2 --memory-limit ") + limit + " " + lk, "needs about");
}

TEST(Cli, LearnStreamsGoalOrdersWhereKeepingThemWouldNotFit) {
  // Four drives toward four goals (the example's two and the same two driven back) on 1 thread:
  // keeping every goal's order needs 4 of them, streaming at most 2. With a limit between the
  // two estimates learn streams them, says so, and writes the posterior of an unlimited run.
  const std::string dir = test::TempDir("cli_stream");
  {
    std::ofstream out(dir + "/demos.csv");
    out << "demo,x,y,t\n"
        << "a,0.75,7.75,0\na,5.0,8.25,1\na,9.75,8.0,2\na,9.75,11.0,3\na,9.75,14.25,4\n"
        << "b,19.25,8.0,0\nb,14.0,7.75,1\nb,9.75,8.25,2\nb,9.75,4.0,3\nb,9.25,0.25,4\n"
        << "ra,9.75,14.25,0\nra,9.75,11.0,1\nra,9.75,8.0,2\nra,5.0,8.25,3\nra,0.75,7.75,4\n"
        << "rb,9.25,0.25,0\nrb,9.75,4.0,1\nrb,9.75,8.25,2\nrb,14.0,7.75,3\nrb,19.25,8.0,4\n";
  }
  const FeatureMap map = io::ReadMap(kMap);
  const MotionGraphSize size = MotionGraph::SizeOf(map);
  const double kept = EstimateMemory(map, size, 1L << 40, 4, false, true, 1).total();
  const double streamed = EstimateMemory(map, size, 1L << 40, 4, false, false, 1).total();
  ASSERT_GT(kept, streamed);
  char limit[64];
  std::snprintf(limit, sizeof limit, "%.17g", (kept + streamed) / 2 / (1024.0 * 1024.0 * 1024.0));
  const std::string args =
      "--threads 1 learn --sweep-order geometric --prior flat --tau 1 --gauge none --map " + kMap +
      " --demos " + dir + "/demos.csv --out ";
  std::string out;
  ASSERT_EQ(Rabrl(args + dir + "/s --memory-limit " + limit, &out), 0) << out;
  EXPECT_NE(out.find("goal orders are built per batch and dropped"), std::string::npos) << out;
  ASSERT_EQ(Rabrl(args + dir + "/k", &out), 0) << out;
  EXPECT_EQ(out.find("built per batch"), std::string::npos) << out;
  auto bytes = [](const std::string& path) {
    std::ifstream f(path);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  EXPECT_FALSE(bytes(dir + "/k/posterior.csv").empty());
  EXPECT_EQ(bytes(dir + "/s/posterior.csv"), bytes(dir + "/k/posterior.csv"));
}

TEST(Cli, LikelihoodJsonMatchesLearnPosterior) {
  // The posterior of `learn` (flat prior) equals one computed from `rabrl likelihood` per vector.
  const std::string dir = test::TempDir("cli_post");
  std::string out;
  ASSERT_EQ(
      Rabrl("learn --quiet --prior flat --beta 0.5 --gauge none --tau 1 --values -1,1 --map " +
                kMap + " --demos " + kDemos + " --out " + dir,
            &out),
      0)
      << out;
  std::vector<double> ll;
  for (double g : {-1, 1})
    for (double m : {-1, 1})
      for (double a : {-1, 1}) {
        ASSERT_EQ(Rabrl("likelihood --beta 0.5 --map " + kMap + " --demos " + kDemos +
                            " --weights grass=" + std::to_string(g) + ",mud=" + std::to_string(m) +
                            ",asphalt=" + std::to_string(a),
                        &out),
                  0);
        ll.push_back(nlohmann::json::parse(out)["total"].get<double>());
      }
  double mx = *std::max_element(ll.begin(), ll.end()), z = 0;
  for (double v : ll) z += std::exp(v - mx);
  std::ifstream csv(dir + "/posterior.csv");
  std::string line;
  std::getline(csv, line);
  for (std::size_t i = 0; i < ll.size(); ++i) {
    ASSERT_TRUE(std::getline(csv, line));
    const double post = std::stod(line.substr(line.rfind(',') + 1));
    // Both sides' values at the starts are held to about 1e-10 relative (|V| ~ 40 nats here:
    // ~1e-8 nats per drive), reached in different sweep orders (learn's cost orders of its
    // batch, likelihood's geometric one): the posteriors agree to ~1e-8 (measured 4.5e-9).
    EXPECT_NEAR(post, std::exp(ll[i] - mx) / z, 5e-8) << line;
  }
}

// Over --max-vectors the unseen classes are summed out: posterior.csv has the seen columns only
// (one row per seen-block vector) and model.json every class.
TEST(Cli, LearnSumsUnseenClassesOutOverMaxVectors) {
  const std::string dir = test::TempDir("cli_unseen");
  io::WriteMap(test::CharMap({"g.gggggg", "g.gg##gg", "g.gggggg", "g.gggggg", "........"}),
               dir + "/map");
  std::ofstream(dir + "/demos.csv") << "demo,x,y\na,1.5,4.5\na,1.5,0.5\na,7.5,0.5\n";
  std::string out;
  ASSERT_EQ(Rabrl("learn --quiet --map " + dir + "/map.yaml --demos " + dir +
                      "/demos.csv --tau 2 --max-vectors 10 --out " + dir + "/m",
                  &out),
            0)
      << out;
  std::ifstream csv(dir + "/m/posterior.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "grass,asphalt,log_prior,log_likelihood,log_posterior,posterior");
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 7);  // 4^2 - 3^2 seen-block vectors; the whole space has 28
  std::ifstream js(dir + "/m/model.json");
  const std::string model((std::istreambuf_iterator<char>(js)), {});
  EXPECT_NE(model.find("seen block, unseen features summed out"), std::string::npos);
  EXPECT_NE(model.find("\"mud\""), std::string::npos);
  // --risk needs the whole table: the summed one has no mud column, and weights alone no table.
  ExpectOneLineError("costmap --map " + dir + "/map.yaml --model " + dir +
                         "/m/model.json --risk mean --out " + dir + "/c",
                     "no column for the map's feature 'mud'");
  ExpectOneLineError("costmap --map " + dir + "/map.yaml --weights grass=0,mud=0,asphalt=1 " +
                         "--risk mean --out " + dir + "/c",
                     "--risk needs --model");
  // The seen block alone over the limit: refused in one line.
  ExpectOneLineError("learn --map " + dir + "/map.yaml --demos " + dir +
                         "/demos.csv --max-vectors 5 --out " + dir + "/n",
                     "seen block alone has 7 vectors");
}

TEST(Cli, ReproduceWritesEveryOutput) {
  // A reduced run (80 m village, 2 runs): every output file exists and parses.
  const std::string dir = test::TempDir("cli_reproduce");
  std::string out;
  ASSERT_EQ(Rabrl("reproduce --quiet --size 80 --runs 2 --out " + dir, &out), 0) << out;
  const auto j = nlohmann::json::parse(std::ifstream(dir + "/results.json"));
  EXPECT_EQ(j["runs"].size(), 2u * 3u * 3u);
  EXPECT_EQ(j["models"].size(), 3u);
  EXPECT_EQ(j["features"], (std::vector<std::string>{"grass", "mud", "asphalt"}));
  std::ifstream rep(dir + "/report.md");
  const std::string report((std::istreambuf_iterator<char>(rep)), {});
  for (const char* t : {"Table I", "Table II", "Table III", "Table IV", "Welch", "Timings"})
    EXPECT_NE(report.find(t), std::string::npos) << t;
  EXPECT_NE(out.find("Table III"), std::string::npos);  // printed too
  for (const char* f :
       {"fig_world.png", "fig_trajectories_T1.png", "fig_trajectories_T2.png",
        "fig_trajectories_T3.png", "fig_scatter.png", "fig_marginals.png", "fig_frontier.png"}) {
    std::ifstream png(dir + "/" + f, std::ios::binary);
    std::string magic(8, '\0');
    ASSERT_TRUE(png.read(magic.data(), 8)) << f;
    EXPECT_EQ(magic, "\x89PNG\r\n\x1a\n") << f;
  }
  // The world files are maps and demonstrations the other commands read.
  std::string info;
  ASSERT_EQ(Rabrl("info " + dir + "/world/village.yaml", &info), 0) << info;
  EXPECT_NE(info.find("mud"), std::string::npos);
  ASSERT_EQ(Rabrl("likelihood --map " + dir + "/world/training.yaml --demos " + dir +
                      "/world/demos.csv --weights grass=-1,mud=-2,asphalt=0",
                  &info),
            0)
      << info;
}

// Outputs are replaced as a set or not at all: a command that fails while writing (here: the
// file size limit, as a full disk would) leaves the previous run's files byte for byte, and a
// command refused before writing creates no --out folder (docs/security.md).
TEST(Cli, AFailedRunLeavesThePreviousOutputSet) {
  const std::string dir = test::TempDir("cli_sets");
  std::string out;
  ASSERT_EQ(
      Rabrl("costmap --map " + kMap + " --weights grass=0,mud=-1,asphalt=1 --out " + dir + "/c",
            &out),
      0)
      << out;
  ASSERT_EQ(
      Rabrl("learn --quiet --map " + kMap + " --demos " + kDemos + " --tau 2 --out " + dir + "/m",
            &out),
      0)
      << out;
  auto slurp = [](const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  std::map<std::string, std::string> before;
  for (const char* f : {"c.yaml", "c.pgm", "c.npy", "c.png", "m/model.json", "m/posterior.csv"})
    before[f] = slurp(dir + "/" + f);
  // 1 KiB (bash counts 1024-byte blocks): the first write of each command fails (SIGXFSZ
  // ignored: EFBIG).
  const std::string limit = "trap '' XFSZ; ulimit -f 1; ";
  EXPECT_NE(test::Run("bash -c \"" + limit + kBin + " costmap --map " + kMap +
                          " --weights grass=-2,mud=-2,asphalt=1 --out " + dir + "/c\"",
                      &out),
            0)
      << out;
  EXPECT_NE(test::Run("bash -c \"" + limit + kBin + " learn --quiet --map " + kMap + " --demos " +
                          kDemos + " --tau 3 --out " + dir + "/m\"",
                      &out),
            0)
      << out;
  EXPECT_NE(out.find("write failed"), std::string::npos) << out;
  for (const auto& [f, bytes] : before) EXPECT_EQ(slurp(dir + "/" + f), bytes) << f;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  // Refused before writing: no folder.
  EXPECT_NE(Rabrl("learn --quiet --map " + kMap + " --demos " + dir + "/missing.csv --out " + dir +
                      "/never",
                  &out),
            0);
  EXPECT_FALSE(std::filesystem::exists(dir + "/never"));
}

// The argument parser's errors have every other error's form and status; numbers out of range
// are refused; a huge or binary field quoted back stays one short line (docs/security.md).
TEST(Cli, ParserErrorsAndMessagesHaveOneForm) {
  const std::string dir = test::TempDir("cli_forms");
  std::string out;
  for (const std::string& args :
       std::vector<std::string>{"learn --bogus", "learn --map", "--threads 100000 info " + kMap,
                                "--seed -1 info " + kMap, "--seed 1e23 info " + kMap}) {
    EXPECT_EQ(Rabrl(args, &out), 1) << args << "\n" << out;
    EXPECT_EQ(out.rfind("rabrl: error: ", 0), 0u) << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  }
  EXPECT_EQ(Rabrl("--seed 18446744073709551615 info " + kMap, &out), 0) << out;
  // A 1 MB demonstration name with control characters in it.
  {
    std::ofstream d(dir + "/d.csv");
    d << "demo,x,y\n" << std::string(1 << 20, 'n') << "\x01\x1b,500,500\n";
  }
  EXPECT_EQ(Rabrl("learn --map " + kMap + " --demos " + dir + "/d.csv --out " + dir + "/m", &out),
            1);
  EXPECT_LT(out.size(), 340u) << out.size();
  EXPECT_EQ(out.find('\x1b'), std::string::npos);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1);
  // plan writes only paths that evaluate reads back.
  ExpectOneLineError("plan --map " + kMap + " --start 1,1 --goal 1,1 --out " + dir + "/p.csv",
                     "same cell");
  // Weights whose costs overflow are refused, not turned into obstacles.
  ExpectOneLineError(
      "costmap --map " + kMap + " --weights grass=1e308,mud=-1e308,asphalt=0 --out " + dir + "/c",
      "not a finite number");
  ExpectOneLineError(
      "costmap --map " + kMap + " --weights grass=1e39,mud=0,asphalt=0 --out " + dir + "/c",
      "outside float32");
}

TEST(Cli, ErrorsAreOneLineAndLeaveNoPartialOutput) {
  const std::string dir = test::TempDir("cli_err");
  ExpectOneLineError("info " + dir + "/nope.yaml", "cannot open");
  ExpectOneLineError("costmap --map " + kMap + " --weights grass=1,mud=0 --out " + dir + "/c",
                     "asphalt");
  ExpectOneLineError(
      "costmap --map " + kMap + " --weights grass=1,mud=0,asphalt=1,water=2 --out " + dir + "/c",
      "water");
  EXPECT_FALSE(std::filesystem::exists(dir + "/c.yaml"));
  std::ofstream(dir + "/bad.csv") << "x,y\n0.75,7.75\n99,99\n";
  ExpectOneLineError("learn --map " + kMap + " --demos " + dir + "/bad.csv --out " + dir + "/m",
                     "bad.csv:3");
  EXPECT_FALSE(std::filesystem::exists(dir + "/m/model.json"));
  ExpectOneLineError("learn --map " + kMap + " --demos " + kDemos +
                         " --prior dirichlet --alpha grass=2,mud=1,asphalt=3 --out " + dir + "/m",
                     "alpha");
  ExpectOneLineError("learn --map " + kMap + " --demos " + kDemos +
                         " --weights -2,-1,0,1,2,3,4,5,6,7,8 --max-vectors 300 --out " + dir + "/m",
                     "too large");
  ExpectOneLineError("likelihood --map " + kMap + " --demos " + kDemos +
                         " --weights grass=0,mud=0,asphalt=0 --base-cost 0.05",
                     "diverged");
  // tau's prior range: below 1.7627 / b Z may be infinite; an empty range.
  ExpectOneLineError(
      "learn --map " + kMap + " --demos " + kDemos + " --tau-min 0.5 --out " + dir + "/t",
      "finite");
  ExpectOneLineError("learn --map " + kMap + " --demos " + kDemos +
                         " --tau-min 10 --tau-max 5 --out " + dir + "/t",
                     "tau_min <= tau_max");
  EXPECT_FALSE(std::filesystem::exists(dir + "/t"));
  ExpectOneLineError("plan --map " + kMap + " --start 1,1 --goal 3,12", "obstacle");
  ExpectOneLineError("plan --map " + kMap + " --start 1,1 --goal 99,1", "outside");
  ExpectOneLineError("evaluate --map " + kMap + " --path " + dir + "/none.csv --danger mud",
                     "cannot open");
  std::ofstream(dir + "/p.csv") << "x,y\n0.75,7.75\n5.0,8.25\n";
  ExpectOneLineError("evaluate --map " + kMap + " --path " + dir + "/p.csv --danger lava", "lava");
  EXPECT_FALSE(std::filesystem::exists(dir + "/m/model.json"));
  // A job that will not fit in memory is refused before it starts, naming what it needs.
  for (const std::string method : {"rabrl", "maxent"})
    ExpectOneLineError("learn --map " + kMap + " --demos " + kDemos + " --method " + method +
                           " --out " + dir + "/mem --memory-limit 0.000001",
                       "needs about");
  ExpectOneLineError("likelihood --map " + kMap + " --demos " + kDemos +
                         " --weights grass=0,mud=-1,asphalt=1 --memory-limit 0.000001",
                     "(--memory-limit)");
  EXPECT_FALSE(std::filesystem::exists(dir + "/mem"));
}

}  // namespace rabrl

namespace rabrl {
namespace {
TEST(Cli, SweepOrdersGiveTheSameModels) {
  // --sweep-order changes how fast the solves converge, not what they converge to: the
  // posterior's marginals and tau's median in soft orders (5 per goal and batch) agree with the
  // cost orders' within the quadrature's tolerance (1e-3), MaxEnt IRL's weights (auto: soft)
  // with the geometric order's within the optimizer's; --max-orders out of range is refused.
  const std::string dir = test::TempDir("cli_orders");
  std::string out;
  const std::string learn = "learn --quiet --prior flat --map " + kMap + " --demos " + kDemos;
  ASSERT_EQ(Rabrl(learn + " --sweep-order cost --out " + dir + "/cost", &out), 0) << out;
  ASSERT_EQ(Rabrl(learn + " --sweep-order soft --max-orders 5 --out " + dir + "/soft", &out), 0)
      << out;
  const auto a = nlohmann::json::parse(std::ifstream(dir + "/cost/model.json"));
  const auto b = nlohmann::json::parse(std::ifstream(dir + "/soft/model.json"));
  for (const auto& f : a["features"]) {
    const auto& ma = a["per_feature"][f.get<std::string>()]["marginal"];
    const auto& mb = b["per_feature"][f.get<std::string>()]["marginal"];
    ASSERT_EQ(ma.size(), mb.size());
    for (std::size_t k = 0; k < ma.size(); ++k)
      EXPECT_NEAR(ma[k].get<double>(), mb[k].get<double>(), 1e-3) << f << " " << k;
  }
  EXPECT_NEAR(a["tau"]["median"].get<double>(), b["tau"]["median"].get<double>(),
              1e-3 * a["tau"]["median"].get<double>());
  const std::string maxent = "learn --quiet --method maxent --map " + kMap + " --demos " + kDemos;
  ASSERT_EQ(Rabrl(maxent + " --out " + dir + "/auto", &out), 0) << out;
  ASSERT_EQ(Rabrl(maxent + " --sweep-order geometric --out " + dir + "/geo", &out), 0) << out;
  const auto c = nlohmann::json::parse(std::ifstream(dir + "/auto/model.json"));
  const auto d = nlohmann::json::parse(std::ifstream(dir + "/geo/model.json"));
  for (std::size_t k = 0; k < c["weights"].size(); ++k)
    EXPECT_NEAR(c["weights"][k].get<double>(), d["weights"][k].get<double>(), 1e-4) << k;
  EXPECT_NE(Rabrl(learn + " --max-orders 0 --out " + dir + "/bad", &out), 0);
  EXPECT_NE(out.find("--max-orders"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad"));
}
}  // namespace
}  // namespace rabrl
