#include "rabrl/drives.h"

#include <algorithm>
#include <cmath>

#include "rabrl/error.h"

namespace rabrl {

TimedPose ToMapFrame(const TimedPose& p, const FrameOffset& o) {
  const double c = std::cos(o.yaw), s = std::sin(o.yaw);
  return {p.t, o.x + c * p.x - s * p.y, o.y + s * p.x + c * p.y,
          std::isnan(p.yaw) ? p.yaw : std::remainder(p.yaw + o.yaw, 2.0 * M_PI)};
}

DriveSplit SplitDrives(std::vector<TimedPose> poses, const DriveSplitOptions& o,
                       const FrameOffset& offset, const FeatureMap* map,
                       const std::string& prefix) {
  if (!(o.max_gap_s > 0.0) || !std::isfinite(o.max_gap_s))
    throw Error("--gap must be a positive number of seconds");
  for (const auto& [b, e] : o.ranges)
    if (!(e >= b) || !std::isfinite(b) || !std::isfinite(e))
      throw Error("--ranges: a range ends before it begins (" + std::to_string(b) + "-" +
                  std::to_string(e) + ")");
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const TimedPose& p = poses[k];
    if (!std::isfinite(p.t) || !std::isfinite(p.x) || !std::isfinite(p.y))
      throw Error("pose " + std::to_string(k) + " (t " + std::to_string(p.t) +
                  " s) is not a finite number");
  }
  std::stable_sort(poses.begin(), poses.end(),
                   [](const TimedPose& a, const TimedPose& b) { return a.t < b.t; });
  DriveSplit out;
  if (poses.empty()) return out;
  out.t0 = poses.front().t;
  // Which range a time falls in (-1: none); with no ranges, all one range.
  auto range_of = [&](double t) {
    if (o.ranges.empty()) return 0;
    for (std::size_t r = 0; r < o.ranges.size(); ++r)
      if (t >= o.ranges[r].first && t <= o.ranges[r].second) return static_cast<int>(r);
    return -1;
  };
  Drive current;
  int current_range = -2;
  double last_t = 0.0;
  auto close = [&] {
    if (current.poses.empty()) return;
    if (static_cast<int>(current.poses.size()) < o.min_poses) {
      ++out.short_drives;
    } else {
      current.name = prefix + std::to_string(out.drives.size());
      out.drives.push_back(std::move(current));
    }
    current = Drive{};
  };
  for (const TimedPose& raw : poses) {
    TimedPose p = ToMapFrame(raw, offset);
    p.t -= out.t0;
    const int r = range_of(p.t);
    if (r < 0) {
      ++out.outside_ranges;
      close();
      continue;
    }
    if (map) {
      const auto cell = map->world_to_cell(p.x, p.y);
      if (!cell) {
        ++out.off_map;
        close();
        continue;
      }
      if (map->is_obstacle(map->index(*cell))) ++out.in_obstacle;
    }
    if (!current.poses.empty() && (r != current_range || p.t - last_t > o.max_gap_s)) close();
    current.poses.push_back(p);
    current_range = r;
    last_t = p.t;
  }
  close();
  return out;
}

}  // namespace rabrl
