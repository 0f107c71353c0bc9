#pragma once
// The ROS side of bag reading, in its own C++17 translation unit (ROS 1's message headers use
// std::allocator<void>::rebind, gone in C++20): plain standard types only.
#include <string>
#include <vector>

namespace rabrl::io::ros_bag {

struct RawPose {
  double t, x, y, yaw;
};

struct Result {
  std::vector<RawPose> poses;
  std::string datatype, frame;
  std::vector<std::string> topics;  // "topic (type)" of every connection
  std::string error;                // empty on success; otherwise what went wrong
  bool has_topic = false;
};

Result Read(const std::string& path, const std::string& topic);

}  // namespace rabrl::io::ros_bag
