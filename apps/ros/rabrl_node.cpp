// rabrl_node (ROS 1, docs/ros.md): subscribes to a semantic grid (nav_msgs/OccupancyGrid whose
// values are class ids of ~legend, -1 unknown) and publishes the learned costmap and the
// uncertainty map as latched nav_msgs/OccupancyGrid (1..99 as map_server scales a costmap, 100
// lethal, -1 unknown). ~model, ~risk and ~uncertain are read again on every grid and on
// ~reload (std_msgs/Empty), which recomputes from the last grid: parameters change at run time
// with `rosparam set` and a reload. Compiled as C++17: ROS 1's message headers need it.
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>

#include <cmath>

#include "costmap_bridge.h"

namespace {

class RabrlNode {
 public:
  RabrlNode() : private_("~") {
    costmap_pub_ = public_.advertise<nav_msgs::OccupancyGrid>("costmap", 1, true);
    uncertainty_pub_ = public_.advertise<nav_msgs::OccupancyGrid>("uncertainty", 1, true);
    grid_sub_ = public_.subscribe("semantic_grid", 1, &RabrlNode::OnGrid, this);
    reload_sub_ = private_.subscribe("reload", 1, &RabrlNode::OnReload, this);
  }

 private:
  void OnGrid(const nav_msgs::OccupancyGrid::ConstPtr& grid) {
    last_ = grid;
    Publish();
  }
  void OnReload(const std_msgs::Empty::ConstPtr&) {
    if (last_) Publish();
  }
  void Publish() {
    rabrl::ros_bridge::Settings s;
    private_.param<std::string>("model", s.model, "");
    private_.param<std::string>("legend", s.legend, "");
    private_.param<std::string>("risk", s.risk, "rabrl");
    private_.param<std::string>("uncertain", s.uncertain, "lowest");
    rabrl::ros_bridge::Grid g;
    g.width = static_cast<int>(last_->info.width);
    g.height = static_cast<int>(last_->info.height);
    g.resolution = last_->info.resolution;
    g.origin_x = last_->info.origin.position.x;
    g.origin_y = last_->info.origin.position.y;
    const auto& q = last_->info.origin.orientation;
    g.origin_yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
    g.values.assign(last_->data.begin(), last_->data.end());
    const rabrl::ros_bridge::Result r = rabrl::ros_bridge::Compute(g, s);
    if (!r.error.empty()) {
      ROS_ERROR("rabrl_node: %s", r.error.c_str());
      return;
    }
    nav_msgs::OccupancyGrid out;
    out.header = last_->header;
    out.info = last_->info;
    out.data = r.costmap;
    costmap_pub_.publish(out);
    out.data = r.uncertainty;
    uncertainty_pub_.publish(out);
    ROS_INFO("rabrl_node: costmap %ux%u, risk %s, cost %.4g .. %.4g per cell length",
             out.info.width, out.info.height, s.risk.c_str(), r.cost_min, r.cost_max);
  }

  ros::NodeHandle public_, private_;
  ros::Publisher costmap_pub_, uncertainty_pub_;
  ros::Subscriber grid_sub_, reload_sub_;
  nav_msgs::OccupancyGrid::ConstPtr last_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "rabrl_node");
  RabrlNode node;
  ros::spin();
  return 0;
}
