#include "ros_node_helper.h"

#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>

namespace rabrl::test {
namespace {

void Init() {
  static bool done = false;
  if (done) return;
  int argc = 1;
  char name[] = "rabrl_node_test";
  char* argv[] = {name, nullptr};
  ros::init(argc, argv, "rabrl_node_test",
            ros::init_options::NoSigintHandler | ros::init_options::AnonymousName);
  done = true;
}

}  // namespace

bool WaitForMaster(double timeout_s) {
  Init();
  const ros::WallTime t0 = ros::WallTime::now();
  while ((ros::WallTime::now() - t0).toSec() < timeout_s) {
    if (ros::master::check()) return true;
    ros::WallDuration(0.1).sleep();
  }
  return false;
}

bool ExchangeWithNode(const NodeGrid& grid,
                      const std::vector<std::pair<std::string, std::string>>& params, bool reload,
                      double timeout_s, std::vector<std::int8_t>* costmap,
                      std::vector<std::int8_t>* uncertainty, std::string* error) {
  Init();
  ros::NodeHandle nh;
  for (const auto& [k, v] : params) ros::param::set(k, v);
  bool got_cost = false, got_unc = false;
  auto on_cost = [&](const nav_msgs::OccupancyGrid::ConstPtr& m) {
    *costmap = m->data;
    got_cost = true;
  };
  auto on_unc = [&](const nav_msgs::OccupancyGrid::ConstPtr& m) {
    *uncertainty = m->data;
    got_unc = true;
  };
  ros::Publisher grid_pub = nh.advertise<nav_msgs::OccupancyGrid>("/semantic_grid", 1, true);
  ros::Publisher reload_pub = nh.advertise<std_msgs::Empty>("/rabrl_node/reload", 1);
  // The node's topics are latched: the first message may be an old one. Drain them, then act.
  ros::Subscriber s1 = nh.subscribe<nav_msgs::OccupancyGrid>("/costmap", 1, on_cost);
  ros::Subscriber s2 = nh.subscribe<nav_msgs::OccupancyGrid>("/uncertainty", 1, on_unc);
  const ros::WallTime t0 = ros::WallTime::now();
  auto wait = [&](const std::function<bool()>& done, double seconds) {
    const ros::WallTime start = ros::WallTime::now();
    while (!done() && (ros::WallTime::now() - start).toSec() < seconds) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
    return done();
  };
  wait([] { return false; }, 0.5);  // latched messages of an earlier exchange
  got_cost = got_unc = false;
  if (reload) {
    if (!wait([&] { return reload_pub.getNumSubscribers() > 0; }, timeout_s)) {
      *error = "the node does not subscribe to /rabrl_node/reload";
      return false;
    }
    reload_pub.publish(std_msgs::Empty());
  } else {
    nav_msgs::OccupancyGrid g;
    g.header.frame_id = "map";
    g.info.width = grid.width;
    g.info.height = grid.height;
    g.info.resolution = static_cast<float>(grid.resolution);
    g.info.origin.position.x = grid.origin_x;
    g.info.origin.position.y = grid.origin_y;
    g.info.origin.orientation.w = 1.0;
    g.data = grid.data;
    grid_pub.publish(g);
  }
  const double left = timeout_s - (ros::WallTime::now() - t0).toSec();
  if (!wait([&] { return got_cost && got_unc; }, left)) {
    *error = "no /costmap and /uncertainty within the timeout";
    return false;
  }
  return true;
}

}  // namespace rabrl::test
