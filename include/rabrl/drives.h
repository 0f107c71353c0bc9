#pragma once
// Drives from a robot's log: timed poses (from a ROS bag or a pose CSV) split into the
// demonstrations `learn` reads. Core only: the readers are in io.h (docs/ros.md).
#include <string>
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl {

// One logged pose: time in seconds, position in metres, yaw in radians (counter-clockwise from
// +x; NaN when the source has none).
struct TimedPose {
  double t = 0.0, x = 0.0, y = 0.0, yaw = 0.0;
};

// A rigid transform from the log's frame into the map's: the pose of the log's frame origin in
// the map frame (`--frame-offset x,y,yaw`), p_map = R(yaw) p + (x, y), yaw_map = yaw_log + yaw.
struct FrameOffset {
  double x = 0.0, y = 0.0, yaw = 0.0;
};
TimedPose ToMapFrame(const TimedPose& p, const FrameOffset& offset);

struct DriveSplitOptions {
  // A new drive starts where consecutive poses are more than this many seconds apart (> 0).
  double max_gap_s = 1.0;
  // Seconds from the first pose: when not empty, only poses inside one of these [begin, end]
  // ranges are kept, one drive per range (split further at gaps).
  std::vector<std::pair<double, double>> ranges;
  int min_poses = 2;  // shorter drives are dropped (counted)
};

struct Drive {
  std::string name;
  std::vector<TimedPose> poses;  // t in seconds from the log's first pose
};

struct DriveSplit {
  std::vector<Drive> drives;
  double t0 = 0.0;          // the log's first time stamp (seconds), subtracted from every t
  long off_map = 0;         // poses dropped: outside the map (a drive is split there)
  long in_obstacle = 0;     // poses kept that lie in an obstacle cell (learn will name them)
  long outside_ranges = 0;  // poses dropped: outside every --ranges range
  long short_drives = 0;    // drives dropped: fewer than min_poses poses
};

// Sorts by time (stable), transforms into the map frame, drops poses off `map` (when given),
// splits at gaps and ranges, names the drives `prefix0`, `prefix1`, ... Throws Error for a
// non-finite pose (naming its index and time), max_gap_s <= 0, or a range with end < begin.
DriveSplit SplitDrives(std::vector<TimedPose> poses, const DriveSplitOptions& options,
                       const FrameOffset& offset, const FeatureMap* map,
                       const std::string& prefix = "drive");

}  // namespace rabrl
