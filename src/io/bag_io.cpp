// ROS 1 bags (Debian's librosbag-storage-dev): the poses of one topic. Built when CMake finds
// the ROS bag headers and libraries (RABRL_HAVE_ROSBAG); otherwise ReadBagPoses says so.
#include "rabrl/error.h"
#include "rabrl/io.h"

#ifdef RABRL_HAVE_ROSBAG
#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "ros_bag_reader.h"
#endif

namespace rabrl::io {

#ifdef RABRL_HAVE_ROSBAG
namespace {

using ReadFunction = decltype(&rabrl_ros_bag_read);

// The reader module, loaded once: $RABRL_ROSBAG_MODULE if set; else librabrl_rosbag_reader.so
// beside the shared library that holds this code, or beside the program; else where the build
// put it. Absolute paths only: a relative one would load from the working directory.
ReadFunction LoadReader() {
  static std::once_flag once;
  static ReadFunction read = nullptr;
  static std::string error;
  std::call_once(once, [] {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("RABRL_ROSBAG_MODULE")) {
      candidates.push_back(env);
    } else {
      const std::string name = "/librabrl_rosbag_reader.so";
      Dl_info self{};
      if (dladdr(reinterpret_cast<void*>(&LoadReader), &self) != 0 && self.dli_fname != nullptr &&
          self.dli_fname[0] == '/')
        candidates.push_back(DirName(self.dli_fname) + name);
      char exe[4096];
      const ssize_t len = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
      if (len > 0) candidates.push_back(DirName(std::string(exe, len)) + name);
      candidates.push_back(RABRL_ROSBAG_MODULE_BUILT);
    }
    for (const std::string& c : candidates) {
      void* handle = dlopen(c.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (handle == nullptr) {
        const char* e = dlerror();
        error = e != nullptr ? e : c + ": cannot be loaded";
        continue;
      }
      read = reinterpret_cast<ReadFunction>(dlsym(handle, "rabrl_ros_bag_read"));
      if (read != nullptr) return;
      error = c + ": no rabrl_ros_bag_read";
    }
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
