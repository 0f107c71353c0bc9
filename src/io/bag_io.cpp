// ROS 1 bags (Debian's librosbag-storage-dev): the poses of one topic. Built when CMake finds
// the ROS bag headers and libraries (RABRL_HAVE_ROSBAG); otherwise ReadBagPoses says so.
#include "rabrl/error.h"
#include "rabrl/io.h"

#ifdef RABRL_HAVE_ROSBAG
#include <dlfcn.h>

#include <mutex>
#include <string>
#include <vector>

#include "ros_bag_reader.h"
#endif

namespace rabrl::io {

#ifdef RABRL_HAVE_ROSBAG
namespace {

using ReadFunction = decltype(&rabrl_ros_bag_read);

// The reader module, loaded once (OpenModule: $RABRL_ROSBAG_MODULE, else beside the library or
// the program, else where the build put it).
ReadFunction LoadReader() {
  static std::once_flag once;
  static ReadFunction read = nullptr;
  static std::string error;
  std::call_once(once, [] {
    void* handle = OpenModule("librabrl_rosbag_reader.so", "RABRL_ROSBAG_MODULE",
                              RABRL_ROSBAG_MODULE_BUILT, false, &error);
    if (handle == nullptr) return;
    read = reinterpret_cast<ReadFunction>(dlsym(handle, "rabrl_ros_bag_read"));
    if (read == nullptr) error = "no rabrl_ros_bag_read in librabrl_rosbag_reader.so";
  });
  if (read == nullptr)
    throw Error("ROS bag support: the reader module did not load (" + error + ")");
  return read;
}

}  // namespace

BagPoses ReadBagPoses(const std::string& path, const std::string& topic) {
  // A regular file; rosbag streams it, so a bag may be larger than the 1 GiB read limit.
  CheckRegularFile(path);
  ros_bag::Result r;
  LoadReader()(path, topic, &r);
  if (!r.error.empty()) throw Error(path + ": not a readable ROS 1 bag (" + r.error + ")");
  if (!r.has_topic) {
    std::string list;
    for (const auto& t : r.topics) list += (list.empty() ? "" : ", ") + t;
    throw Error(path + ": no topic " + topic + "; topics: " + (list.empty() ? "none" : list));
  }
  if (r.datatype != "nav_msgs/Odometry" && r.datatype != "geometry_msgs/PoseStamped" &&
      r.datatype != "geometry_msgs/PoseWithCovarianceStamped")
    throw Error(path + ": topic " + topic + " is " + r.datatype +
                "; supported: nav_msgs/Odometry, geometry_msgs/PoseStamped, "
                "geometry_msgs/PoseWithCovarianceStamped");
  BagPoses out;
  out.datatype = r.datatype;
  out.frame = r.frame;
  for (const auto& p : r.poses) out.poses.push_back({p.t, p.x, p.y, p.yaw});
  return out;
}

bool HaveBagSupport() { return true; }

#else

BagPoses ReadBagPoses(const std::string& path, const std::string&) {
  throw Error(path +
              ": this rabrl was built without ROS bag support (install "
              "librosbag-storage-dev, libnav-msgs-dev, libgeometry-msgs-dev and "
              "pluginlib-dev, then rebuild)");
}

bool HaveBagSupport() { return false; }

#endif

}  // namespace rabrl::io
