// Compiled as C++17 (see ros_bag_reader.h).
#include "ros_bag_reader.h"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <cmath>

namespace rabrl::io::ros_bag {
namespace {

double Yaw(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

RawPose FromPose(const geometry_msgs::Pose& p, const ros::Time& stamp, const ros::Time& rx) {
  // The message's own stamp, or the bag's receive time when the stamp is unset.
  const double t = stamp.isZero() ? rx.toSec() : stamp.toSec();
  return {t, p.position.x, p.position.y, Yaw(p.orientation)};
}

}  // namespace

static Result Read(const std::string& path, const std::string& topic) {
  Result out;
  try {
    rosbag::Bag bag(path, rosbag::bagmode::Read);
    for (const rosbag::ConnectionInfo* c : rosbag::View(bag).getConnections()) {
      out.topics.push_back(c->topic + " (" + c->datatype + ")");
      if (c->topic == topic) {
        out.has_topic = true;
        out.datatype = c->datatype;
      }
    }
    if (!out.has_topic) return out;
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic))) {
      if (auto o = m.instantiate<nav_msgs::Odometry>()) {
        out.poses.push_back(FromPose(o->pose.pose, o->header.stamp, m.getTime()));
        out.frame = o->header.frame_id;
      } else if (auto s = m.instantiate<geometry_msgs::PoseStamped>()) {
        out.poses.push_back(FromPose(s->pose, s->header.stamp, m.getTime()));
        out.frame = s->header.frame_id;
      } else if (auto w = m.instantiate<geometry_msgs::PoseWithCovarianceStamped>()) {
        out.poses.push_back(FromPose(w->pose.pose, w->header.stamp, m.getTime()));
        out.frame = w->header.frame_id;
      }
    }
  } catch (const std::exception& e) {
    out.error = std::string(e.what()).substr(0, 200);
  }
  return out;
}

}  // namespace rabrl::io::ros_bag

extern "C" void rabrl_ros_bag_read(const std::string& path, const std::string& topic,
                                   rabrl::io::ros_bag::Result* out) {
  *out = rabrl::io::ros_bag::Read(path, topic);
}
