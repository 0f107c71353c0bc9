#pragma once
// The learned costmap of a semantic grid, for rabrl_node: plain standard types only, because
// the node is compiled as C++17 (ROS 1's message headers) and rabrl as C++20.
//
// Grids are ROS OccupancyGrid order: row-major from the origin cell, the lower-left one (y up);
// values: a class id per cell (the legend's index), -1 unknown.
#include <cstdint>
#include <string>
#include <vector>

namespace rabrl::ros_bridge {

struct Grid {
  int width = 0, height = 0;
  double resolution = 1.0, origin_x = 0.0, origin_y = 0.0, origin_yaw = 0.0;
  std::vector<int> values;
};

struct Settings {
  std::string model;                 // model.json from `rabrl learn`
  std::string legend;                // "grass,mud,asphalt,building:obstacle": class id = position
  std::string risk = "rabrl";        // costmap's --risk
  std::string uncertain = "lowest";  // costmap's --uncertain
};

struct Result {
  // OccupancyGrid data: the costmap as map_server scales it (1..99 over the grid's cost range,
  // 100 lethal, -1 unknown) and the uncertainty map (the normalized entropy of each cell's class,
  // 1 + 98 H, obstacles 100, unknown -1).
  std::vector<std::int8_t> costmap, uncertainty;
  double cost_min = 0.0, cost_max = 0.0;
  std::string error;  // empty on success: one line naming what is wrong
};

Result Compute(const Grid& grid, const Settings& settings);

}  // namespace rabrl::ros_bridge
