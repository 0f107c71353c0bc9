#pragma once
// The ROS side of bag reading: a module of its own (librabrl_rosbag_reader.so, C++17 because
// ROS 1's message headers use std::allocator<void>::rebind, gone in C++20) that bag_io.cpp
// loads when a bag is read, so that no other program loads the ROS libraries. Plain standard
// types only across the boundary.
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

}  // namespace rabrl::io::ros_bag

// The module's one entry point, found by name: fills *out (its error says what went wrong).
extern "C" void rabrl_ros_bag_read(const std::string& path, const std::string& topic,
                                   rabrl::io::ros_bag::Result* out);
