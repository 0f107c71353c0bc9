#include "ros_bag_writer.h"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <std_msgs/String.h>

#include <cmath>

namespace rabrl::test {

void WriteTestBag(const std::string& path, const std::vector<BagPose>& poses) {
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  for (const BagPose& p : poses) {
    const ros::Time t(p.t);
    geometry_msgs::Pose pose;
    pose.position.x = p.x;
    pose.position.y = p.y;
    pose.orientation.z = std::sin(p.yaw / 2);  // a rotation about z
    pose.orientation.w = std::cos(p.yaw / 2);
    nav_msgs::Odometry o;
    o.header.stamp = t;
    o.header.frame_id = "odom";
    o.pose.pose = pose;
    bag.write("/odom", t, o);
    geometry_msgs::PoseStamped s;
    s.header.frame_id = "map";  // stamp 0: the receive time counts
    s.pose = pose;
    bag.write("/pose", t, s);
    geometry_msgs::PoseWithCovarianceStamped w;
    w.header.stamp = t;
    w.header.frame_id = "map";
    w.pose.pose = pose;
    bag.write("/amcl_pose", t, w);
    std_msgs::String str;
    str.data = "hello";
    bag.write("/chatter", t, str);
  }
}

}  // namespace rabrl::test
