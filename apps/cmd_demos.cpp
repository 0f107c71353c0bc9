// `rabrl demos`: demonstrations from a robot's log (a ROS 1 bag or a pose CSV), docs/ros.md.
#include <cstdio>

#include "cli_common.h"
#include "rabrl/drives.h"
#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::cli {
namespace {

// "0-30,45.5-90" (seconds from the first pose).
std::vector<std::pair<double, double>> ParseRanges(const std::string& spec) {
  std::vector<std::pair<double, double>> out;
  std::size_t at = 0;
  while (at <= spec.size() && !spec.empty()) {
    const std::size_t comma = spec.find(',', at);
    const std::string item =
        spec.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    const std::size_t dash = item.find('-', 1);  // a leading '-' is a sign
    if (dash == std::string::npos)
      throw Error("--ranges: '" + item + "' is not BEGIN-END (seconds from the first pose)");
    out.push_back({io::ParseNumber(item.substr(0, dash), "--ranges"),
                   io::ParseNumber(item.substr(dash + 1), "--ranges")});
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  return out;
}

}  // namespace

void AddDemos(CLI::App& root) {
  auto* app = root.add_subcommand(
      "demos",
      "Demonstrations from a robot's log: a ROS 1 bag topic or a pose CSV, split into drives");
  static std::string bag, topic, poses_csv, map_path, ranges, offset, out, prefix = "drive";
  static DriveSplitOptions o;
  auto* b = app->add_option("--bag", bag, "ROS 1 bag");
  app->add_option("--topic", topic,
                  "With --bag: nav_msgs/Odometry, geometry_msgs/PoseStamped or "
                  "PoseWithCovarianceStamped topic");
  app->add_option("--poses", poses_csv, "Pose CSV with columns t, x, y[, yaw]")->excludes(b);
  app->add_option("--map", map_path, "Map: poses off it are dropped (counted), drives split there");
  app->add_option("--gap", o.max_gap_s, "Split drives where poses are more than this many s apart")
      ->capture_default_str();
  app->add_option(
      "--ranges", ranges,
      "Keep only these time ranges, one drive each: BEGIN-END,... (s from the first pose)");
  app->add_option("--frame-offset", offset,
                  "x,y,yaw: the pose of the log's frame in the map frame (metres, radians)");
  app->add_option("--min-poses", o.min_poses, "Drop drives with fewer poses")
      ->capture_default_str();
  app->add_option("--prefix", prefix, "Drive names: PREFIX0, PREFIX1, ...")->capture_default_str();
  app->add_option("--out", out, "Demonstrations CSV to write (demo,t,x,y,yaw)")->required();
  commands().push_back(
      {app, [] {
         if (bag.empty() == poses_csv.empty()) throw Error("demos needs --bag or --poses");
         if (!bag.empty() && topic.empty()) throw Error("--bag needs --topic");
         if (!ranges.empty()) o.ranges = ParseRanges(ranges);
         FrameOffset f;
         if (!offset.empty()) {
           const auto v = io::ParseNumberList(offset, "--frame-offset");
           if (v.size() != 3) throw Error("--frame-offset must be x,y,yaw");
           f = {v[0], v[1], v[2]};
         }
         std::vector<TimedPose> poses;
         std::string datatype = "pose CSV", frame;
         if (!bag.empty()) {
           io::BagPoses bp = io::ReadBagPoses(bag, topic);
           poses = std::move(bp.poses);
           datatype = bp.datatype;
           frame = bp.frame;
         } else {
           poses = io::ReadPoseCsv(poses_csv);
         }
         FeatureMap map;
         if (!map_path.empty()) map = io::ReadMap(map_path);
         const DriveSplit split =
             SplitDrives(poses, o, f, map_path.empty() ? nullptr : &map, prefix);
         if (split.drives.empty())
           throw Error((bag.empty() ? poses_csv : bag) + ": no drive of " +
                       std::to_string(o.min_poses) + " or more poses (" +
                       std::to_string(poses.size()) + " poses read)");
         io::WriteDrives(out, split);
         std::printf("source: %s  # %s\n", (bag.empty() ? poses_csv : bag + " " + topic).c_str(),
                     datatype.c_str());
         if (!frame.empty())
           std::printf("frame: %s  # the messages' header.frame_id\n", frame.c_str());
         long kept = 0;
         for (const auto& d : split.drives) kept += static_cast<long>(d.poses.size());
         std::printf("poses: %zu\nkept: %ld\ndrives: %zu\n", poses.size(), kept,
                     split.drives.size());
         std::printf("t0: %.9f  # seconds: the first pose's time stamp; t in the CSV is from it\n",
                     split.t0);
         std::printf("dropped_off_map: %ld\ndropped_outside_ranges: %ld\n", split.off_map,
                     split.outside_ranges);
         std::printf("dropped_short_drives: %ld  # fewer than %d poses\n", split.short_drives,
                     o.min_poses);
         std::printf("in_obstacles: %ld  # kept poses on obstacle cells (learn names them)\n",
                     split.in_obstacle);
         return 0;
       }});
}

}  // namespace rabrl::cli
