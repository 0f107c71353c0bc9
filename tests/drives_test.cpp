// Drives from robot logs: splitting by gaps and ranges, the frame offset, poses off the map; a
// ROS 1 bag written with the rosbag API and read back; the `demos` command end to end.
#include "rabrl/drives.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "rabrl/io.h"
#include "test_util.h"
#ifdef RABRL_HAVE_ROSBAG
#include "ros_bag_writer.h"
#endif

namespace rabrl {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<TimedPose> Line(double t0, double dt, int n, double x0, double y) {
  std::vector<TimedPose> out;
  for (int k = 0; k < n; ++k) out.push_back({t0 + k * dt, x0 + 0.5 * k, y, 0.0});
  return out;
}

TEST(Drives, SplitAtGapsAndRanges) {
  auto poses = Line(100.0, 0.1, 10, 1.0, 1.0);            // 100.0 .. 100.9
  const auto more = Line(105.0, 0.1, 10, 1.0, 2.0);       // a 4.1 s gap
  poses.insert(poses.end(), more.rbegin(), more.rend());  // out of order: sorted by time
  DriveSplitOptions o;
  DriveSplit s = SplitDrives(poses, o, {}, nullptr);
  ASSERT_EQ(s.drives.size(), 2u);
  EXPECT_DOUBLE_EQ(s.t0, 100.0);
  EXPECT_EQ(s.drives[0].name, "drive0");
  EXPECT_EQ(s.drives[1].poses.size(), 10u);
  EXPECT_NEAR(s.drives[1].poses.front().t, 5.0, 1e-12);
  EXPECT_NEAR(s.drives[1].poses.front().y, 2.0, 1e-12);
  o.max_gap_s = 10.0;
  EXPECT_EQ(SplitDrives(poses, o, {}, nullptr).drives.size(), 1u);
  // Ranges from the first pose: [0.2, 0.5] and [5.0, 5.3], four poses each.
  o.ranges = {{0.2, 0.5 + 1e-9}, {5.0, 5.3 + 1e-9}};
  s = SplitDrives(poses, o, {}, nullptr);
  ASSERT_EQ(s.drives.size(), 2u);
  EXPECT_EQ(s.drives[0].poses.size(), 4u);
  EXPECT_EQ(s.outside_ranges, 12);
  // Too short: dropped and counted.
  o = {};
  o.min_poses = 11;
  s = SplitDrives(poses, o, {}, nullptr);
  EXPECT_TRUE(s.drives.empty());
  EXPECT_EQ(s.short_drives, 2);
  // Errors.
  o = {};
  o.max_gap_s = 0;
  EXPECT_NE(test::ErrorOf([&] { SplitDrives(poses, o, {}, nullptr); }).find("--gap"),
            std::string::npos);
  auto bad = poses;
  bad[3].x = std::nan("");
  EXPECT_NE(test::ErrorOf([&] { SplitDrives(bad, {}, {}, nullptr); }).find("not a finite"),
            std::string::npos);
}

TEST(Drives, FrameOffsetAndTheMap) {
  // The log frame rotated by 90 degrees and shifted by (10, 0): (1, 0, yaw 0) -> (10, 1, pi/2).
  const TimedPose p = ToMapFrame({0.0, 1.0, 0.0, 0.0}, {10.0, 0.0, kPi / 2});
  EXPECT_NEAR(p.x, 10.0, 1e-12);
  EXPECT_NEAR(p.y, 1.0, 1e-12);
  EXPECT_NEAR(p.yaw, kPi / 2, 1e-12);
  // A 4 x 3 map of 1 m cells: a drive that leaves it is split there, the poses off it counted.
  const FeatureMap map = test::CharMap({"....", ".#..", "...."});
  std::vector<TimedPose> poses;
  for (int k = 0; k < 12; ++k) poses.push_back({0.1 * k, 0.5 + 0.5 * k, 0.5, 0.0});  // x to 6
  for (int k = 0; k < 4; ++k) poses.push_back({1.2 + 0.1 * k, 3.5 - 0.8 * k, 2.5, kPi});
  const DriveSplit s = SplitDrives(poses, {}, {}, &map);
  EXPECT_EQ(s.off_map, 5);  // x = 4, 4.5, .., 6 (k = 7..11): off the 4 m wide map
  ASSERT_EQ(s.drives.size(), 2u);
  EXPECT_EQ(s.drives[0].poses.size(), 7u);  // x = 0.5 .. 3.5
  EXPECT_EQ(s.drives[1].poses.size(), 4u);
  // (1.5, 1.5) is the obstacle cell (col 1, row 1): not on either drive here.
  EXPECT_EQ(s.in_obstacle, 0);
}

TEST(Drives, PoseCsvAndTheDemosCommand) {
  const std::string dir = test::TempDir("drives_csv");
  std::ofstream(dir + "/poses.csv") << "# a log\nt,x,y,yaw\n0,1,7.5,0\n0.5,3,7.5,0\n1.0,5,7.7,0\n"
                                       "9,10,7.5,0\n9.5,12,7.5,0\n";
  const auto poses = io::ReadPoseCsv(dir + "/poses.csv");
  ASSERT_EQ(poses.size(), 5u);
  EXPECT_DOUBLE_EQ(poses[2].y, 7.7);
  const std::string map = std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml";
  std::string out;
  ASSERT_EQ(test::Run(std::string(RABRL_BINARY) + " demos --poses " + dir + "/poses.csv --map " +
                          map + " --out " + dir + "/demos.csv",
                      &out),
            0)
      << out;
  EXPECT_NE(out.find("drives: 2"), std::string::npos) << out;
  const auto demos = io::ReadDemonstrations(dir + "/demos.csv", io::ReadMap(map));
  EXPECT_EQ(demos.size(), 2u);
  std::ofstream(dir + "/bad.csv") << "t,x\n0,1\n";
  EXPECT_NE(test::Run(std::string(RABRL_BINARY) + " demos --poses " + dir + "/bad.csv --out " +
                          dir + "/x.csv",
                      &out),
            0);
  EXPECT_NE(out.find("bad.csv:1: header must name columns t, x and y"), std::string::npos) << out;
  // The command's own errors: one line, non-zero, no file.
  const std::string demos_cmd = std::string(RABRL_BINARY) + " demos --poses " + dir + "/poses.csv ";
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--ranges 5", "--ranges: '5' is not BEGIN-END"},
           {"--frame-offset 1,2", "--frame-offset must be x,y,yaw"},
           {"--min-poses 100", "no drive of 100 or more poses (5 poses read)"},
           {"--gap 0", "--gap must be a positive number"}}) {
    EXPECT_NE(test::Run(demos_cmd + args + " --out " + dir + "/e.csv", &out), 0) << args;
    EXPECT_NE(out.find(needle), std::string::npos) << args << ": " << out;
  }
  EXPECT_FALSE(std::ifstream(dir + "/e.csv").good());
}

#ifdef RABRL_HAVE_ROSBAG
TEST(Drives, RosBagWrittenAndReadBack) {
  const std::string dir = test::TempDir("drives_bag");
  std::vector<test::BagPose> logged;
  for (int k = 0; k < 20; ++k) logged.push_back({1000.0 + 0.2 * k, 1.0 + 0.4 * k, 7.8, 0.3});
  for (int k = 0; k < 20; ++k) logged.push_back({1010.0 + 0.2 * k, 9.6, 1.0 + 0.6 * k, 1.5});
  test::WriteTestBag(dir + "/run.bag", logged);
  for (const char* topic : {"/odom", "/pose", "/amcl_pose"}) {
    const io::BagPoses b = io::ReadBagPoses(dir + "/run.bag", topic);
    ASSERT_EQ(b.poses.size(), logged.size()) << topic;
    for (std::size_t k = 0; k < logged.size(); ++k) {
      EXPECT_NEAR(b.poses[k].t, logged[k].t, 1e-6) << topic;
      EXPECT_NEAR(b.poses[k].x, logged[k].x, 1e-12);
      EXPECT_NEAR(b.poses[k].y, logged[k].y, 1e-12);
      EXPECT_NEAR(b.poses[k].yaw, logged[k].yaw, 1e-9);
    }
  }
  EXPECT_EQ(io::ReadBagPoses(dir + "/run.bag", "/odom").frame, "odom");
  EXPECT_EQ(io::ReadBagPoses(dir + "/run.bag", "/odom").datatype, "nav_msgs/Odometry");
  const std::string e1 = test::ErrorOf([&] { io::ReadBagPoses(dir + "/run.bag", "/gps"); });
  EXPECT_NE(e1.find("run.bag: no topic /gps; topics:"), std::string::npos) << e1;
  EXPECT_NE(e1.find("/odom (nav_msgs/Odometry)"), std::string::npos) << e1;
  EXPECT_NE(test::ErrorOf([&] {
              io::ReadBagPoses(dir + "/run.bag", "/chatter");
            }).find("is std_msgs/String; supported:"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { io::ReadBagPoses(dir, "/odom"); }).find("not a regular file"),
            std::string::npos);
  std::ofstream(dir + "/not.bag") << "hello";
  EXPECT_NE(test::ErrorOf([&] {
              io::ReadBagPoses(dir + "/not.bag", "/odom");
            }).find("not.bag: not a readable ROS 1 bag"),
            std::string::npos);
  // The command: two drives (a 6.2 s gap), readable by learn's reader.
  const std::string map = std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml";
  std::string out;
  ASSERT_EQ(test::Run(std::string(RABRL_BINARY) + " demos --bag " + dir + "/run.bag --topic " +
                          "/odom --map " + map + " --out " + dir + "/demos.csv",
                      &out),
            0)
      << out;
  EXPECT_NE(out.find("drives: 2"), std::string::npos) << out;
  EXPECT_NE(out.find("frame: odom"), std::string::npos) << out;
  EXPECT_EQ(io::ReadDemonstrations(dir + "/demos.csv", io::ReadMap(map)).size(), 2u);
  // The reader is a module loaded on the first bag: the program itself does not load the ROS
  // libraries, and a module that cannot be loaded is one line and no output file.
  ASSERT_EQ(test::Run("ldd " + std::string(RABRL_BINARY), &out), 0) << out;
  EXPECT_EQ(out.find("librosbag"), std::string::npos) << out;
  const std::string missing = dir + "/no_such_module.so";
  EXPECT_NE(test::Run("RABRL_ROSBAG_MODULE=" + missing + " " + std::string(RABRL_BINARY) +
                          " demos --bag " + dir + "/run.bag --topic /odom --map " + map +
                          " --out " + dir + "/none.csv",
                      &out),
            0);
  EXPECT_NE(out.find("the reader module did not load (" + missing), std::string::npos) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_FALSE(std::ifstream(dir + "/none.csv").good());
}
#endif

}  // namespace
}  // namespace rabrl
