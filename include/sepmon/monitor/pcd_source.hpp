#pragma once
// A PCD sequence folder as the monitor's frame source (docs/formats.md, ## PCD sequence
// input): the recording layout (rig.yaml, frames.csv, robot/joint_states.csv, optional
// OpenPose files and ground truth, read by io::Recording and RecordingSource) with clouds/
// (perception::PcdSequence: fused world-frame clouds, or per camera) instead of depth images.
#include <memory>
#include <string>

#include "sepmon/io/recording.hpp"
#include "sepmon/monitor/frame_source.hpp"
#include "sepmon/monitor/recording_source.hpp"
#include "sepmon/perception/pcd_reader.hpp"

namespace sepmon::monitor {

class PcdSource : public FrameSource {
 public:
  /// Opens `dir`. Throws sepmon::InputError naming the file when rig.yaml, frames.csv or the
  /// joint states are missing or malformed, or when dir/clouds holds no frame.
  PcdSource(const std::string& dir, perception::OpenPoseReaderConfig openpose);
  ~PcdSource() override;

  const io::Recording& recording() const { return *recording_; }
  const perception::PcdSequence& clouds() const { return *clouds_; }
  const io::Rig& rig() const override { return recording_->rig(); }
  std::size_t size() const override { return recording_->numFrames(); }
  long frameNumber(std::size_t i) const override { return recording_->frames().at(i).frame; }
  double frameTime(std::size_t i) const override { return recording_->frames().at(i).t; }
  /// Row i of frames.csv: joint state, OpenPose files and frame times as RecordingSource reads
  /// them, and the frame's cloud in out.cloud. A missing, truncated or corrupt PCD file is the
  /// frame's fault (out.cloud_fault, or a kMissing camera), never an exception. The depth
  /// images are not read (out.cameras[c].depth_ok is false).
  void read(std::size_t i, FrameInput& out) const override;

 private:
  std::unique_ptr<io::Recording> recording_;
  std::unique_ptr<RecordingSource> frames_;
  std::unique_ptr<perception::PcdSequence> clouds_;         // its read() reuses a scratch cloud
  mutable std::shared_ptr<perception::FusedCloud> buffer_;  // reused once out.cloud lets go
};

}  // namespace sepmon::monitor
