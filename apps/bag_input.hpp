#pragma once
// Shared by `sepmon monitor` and `sepmon convert`: the options that turn one RealSense bag per
// camera into a frame source (docs/formats.md, ## RealSense bag input).
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "sepmon/common/error.hpp"
#include "sepmon/io/rig.hpp"
#include "sepmon/monitor/bag_source.hpp"

namespace sepmon::app {

struct BagInputArgs {
  std::string rig;
  std::string joints;  // CSV, or a bag holding --joints-topic
  std::string joints_topic;
  std::string depth_topic, info_topic;
  std::string time_base = "header";
  std::vector<double> clock_offsets;
  double tolerance_ms = -1.0;
  bool zero_time = false;
};

inline bool isBagPath(const std::string& path) {
  return path.size() > 4 && path.compare(path.size() - 4, 4, ".bag") == 0;
}

inline void addBagOptions(CLI::App& sub, BagInputArgs& a) {
  sub.add_option("--rig", a.rig, "rig.yaml for bag input (extrinsics, robot, fps)")
      ->check(CLI::ExistingFile);
  sub.add_option("--joints", a.joints,
                 "bag input: joint states, a joint_states.csv (times on the timeline) or a .bag "
                 "with --joints-topic");
  sub.add_option("--joints-topic", a.joints_topic,
                 "bag input: sensor_msgs/JointState topic (in --joints BAG or a camera bag)");
  sub.add_option("--depth-topic", a.depth_topic,
                 "bag input: sensor_msgs/Image depth topic (default: the RealSense SDK's)");
  sub.add_option("--info-topic", a.info_topic, "bag input: sensor_msgs/CameraInfo topic");
  sub.add_option("--time-base", a.time_base,
                 "bag input: frame times from the image 'header' stamp or the bag 'record' time");
  sub.add_option("--clock-offset", a.clock_offsets,
                 "bag input: s added to each camera's clock (one per bag; default automatic)")
      ->delimiter(',');
  sub.add_option("--tolerance-ms", a.tolerance_ms,
                 "bag input: alignment tolerance (default half a frame period)");
  sub.add_flag("--zero-time", a.zero_time, "bag input: the first frame is at t = 0");
}

/// The frame source of `bags`; prints the source's warnings to stderr.
inline std::unique_ptr<monitor::BagSource> openBagSource(const std::vector<std::string>& bags,
                                                         const BagInputArgs& a) {
  if (a.rig.empty()) throw InputError("bag input needs --rig rig.yaml", "", -1, "--rig");
  const io::Rig rig = io::readRig(a.rig);
  monitor::BagSourceOptions o;
  o.depth.depth_topic = a.depth_topic;
  o.depth.info_topic = a.info_topic;
  try {
    o.depth.time_base = io::bagTimeBaseFromString(a.time_base);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what(), "", -1, "--time-base");
  }
  o.clock_offsets = a.clock_offsets;
  o.tolerance_s = a.tolerance_ms < 0 ? -1.0 : a.tolerance_ms * 1e-3;
  o.zero_time = a.zero_time;
  o.joints_topic = a.joints_topic;
  if (isBagPath(a.joints))
    o.joints_bag = a.joints;
  else
    o.joints_csv = a.joints;
  if (!o.joints_bag.empty() && o.joints_topic.empty())
    throw InputError("a joint-state bag needs --joints-topic", a.joints, -1, "--joints-topic");
  auto source = std::make_unique<monitor::BagSource>(bags, rig, o);
  for (const std::string& w : source->warnings()) std::cerr << "warning: " << w << "\n";
  return source;
}

}  // namespace sepmon::app
