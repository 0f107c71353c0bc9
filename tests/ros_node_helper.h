#pragma once
// The ROS side of tests/ros_node_test.cpp, in a C++17 translation unit (ROS 1's headers).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace rabrl::test {

struct NodeGrid {
  int width = 0, height = 0;
  double resolution = 1.0, origin_x = 0.0, origin_y = 0.0;
  std::vector<std::int8_t> data;  // OccupancyGrid order: rows from the bottom
};

// Connects to the master (ros::init once per process, from ROS_MASTER_URI), sets the parameters,
// then publishes `grid` on /semantic_grid (reload false) or an Empty on /rabrl_node/reload, and
// waits up to timeout_s for the next /costmap and /uncertainty. False (and *error) on timeout.
bool ExchangeWithNode(const NodeGrid& grid,
                      const std::vector<std::pair<std::string, std::string>>& params, bool reload,
                      double timeout_s, std::vector<std::int8_t>* costmap,
                      std::vector<std::int8_t>* uncertainty, std::string* error);

// Whether the master answers within timeout_s.
bool WaitForMaster(double timeout_s);

}  // namespace rabrl::test
