#pragma once
// Writes a ROS 1 bag with the rosbag API for the tests (a C++17 translation unit: ROS 1's
// message headers do not compile as C++20).
#include <string>
#include <vector>

namespace rabrl::test {

struct BagPose {
  double t, x, y, yaw;
};

// Topic /odom (nav_msgs/Odometry, frame "odom"), /pose (geometry_msgs/PoseStamped, frame "map",
// header stamps 0 so the receive time counts), /amcl_pose (PoseWithCovarianceStamped) and /chatter
// (std_msgs/String), each with `poses`.
void WriteTestBag(const std::string& path, const std::vector<BagPose>& poses);

}  // namespace rabrl::test
