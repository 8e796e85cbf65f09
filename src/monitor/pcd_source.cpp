#include "sepmon/monitor/pcd_source.hpp"

#include <exception>

namespace sepmon::monitor {

PcdSource::PcdSource(const std::string& dir, perception::OpenPoseReaderConfig openpose)
    : recording_(std::make_unique<io::Recording>(io::Recording::open(dir))),
      frames_(std::make_unique<RecordingSource>(*recording_, std::move(openpose))),
      clouds_(std::make_unique<perception::PcdSequence>(dir, recording_->rig().cameras)) {}

PcdSource::~PcdSource() = default;

void PcdSource::read(std::size_t i, FrameInput& out) const {
  out.cloud.reset();  // lets go of the last frame's cloud so that its buffer can be reused
  frames_->read(i, out);
  for (CameraInput& cam : out.cameras) {  // the cloud replaces the depth images
    cam.depth = cv::Mat();
    cam.depth_ok = false;
    cam.depth_fault.clear();
  }
  out.cloud_fault.clear();
  if (!buffer_ || buffer_.use_count() > 1) buffer_ = std::make_shared<perception::FusedCloud>();
  try {
    clouds_->read(out.frame, *buffer_);
    out.cloud = buffer_;
  } catch (const std::exception& e) {
    out.cloud_fault = std::string("cloud: ") + e.what();
  }
}

}  // namespace sepmon::monitor
