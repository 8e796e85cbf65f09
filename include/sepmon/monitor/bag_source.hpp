#pragma once
// One RealSense (or plain ROS) bag per camera as the monitor's frame source (docs/formats.md,
// ## RealSense bag input): extrinsics from the rig, intrinsics and depth scale from each bag
// (a mismatch with the rig is a warning naming both values), camera clocks aligned by nearest
// timestamp, joint states from a CSV or a sensor_msgs/JointState topic.
#include <memory>
#include <string>
#include <vector>

#include "sepmon/io/bag_alignment.hpp"
#include "sepmon/io/joint_states.hpp"
#include "sepmon/io/realsense_bag.hpp"
#include "sepmon/monitor/frame_source.hpp"

namespace sepmon::monitor {

struct BagSourceOptions {
  io::DepthBagOptions depth;          // topics and time base, the same for every bag
  std::vector<double> clock_offsets;  // s per camera, added to its times; empty = automatic
  double tolerance_s = -1.0;          // alignment tolerance; < 0 = half a frame period
  bool zero_time = false;             // shift the timeline so that its first frame is at t = 0
  std::string joints_csv;             // robot/joint_states.csv layout, times on the timeline
  std::string joints_topic;           // sensor_msgs/JointState topic ("" = none)
  std::string joints_bag;             // bag holding joints_topic ("" = the camera bags)
};

class BagSource : public FrameSource {
 public:
  /// `bags[c]` is rig camera c's bag. Throws sepmon::InputError (file, topic, field) on a
  /// missing or unreadable bag, a camera count mismatch, an image size that differs from the
  /// rig's, or a joint-state source that cannot be read.
  BagSource(const std::vector<std::string>& bags, const io::Rig& rig,
            const BagSourceOptions& options);
  ~BagSource() override;

  /// The rig with each camera's intrinsics and depth scale taken from its bag.
  const io::Rig& rig() const override { return rig_; }
  /// Mismatches between bag and rig, and what the bag reader could not use.
  const std::vector<std::string>& warnings() const { return warnings_; }
  const std::vector<io::AlignedFrame>& alignment() const { return frames_; }
  const std::vector<double>& clockOffsets() const { return offsets_; }
  /// Joint states on the timeline (empty when none were given).
  const io::JointStates& jointStates() const { return joints_; }

  std::size_t size() const override { return frames_.size(); }
  long frameNumber(std::size_t i) const override { return static_cast<long>(i); }
  double frameTime(std::size_t i) const override { return frames_.at(i).t - shift_; }
  void read(std::size_t i, FrameInput& out) const override;

 private:
  void compareWithRig(std::size_t cam, const io::DepthBag& bag);
  void readJointTopic(const BagSourceOptions& options);
  io::Rig rig_;
  std::vector<std::unique_ptr<io::DepthBag>> bags_;
  std::vector<std::vector<double>> times_;  // per camera, on the common clock
  std::vector<double> offsets_;
  std::vector<io::AlignedFrame> frames_;
  double shift_ = 0.0;  // subtracted from timeline times (zero_time)
  io::JointStates joints_;
  std::vector<std::string> warnings_;
};

}  // namespace sepmon::monitor
