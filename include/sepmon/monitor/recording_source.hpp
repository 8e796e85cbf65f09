#pragma once
// Reads frames of a recording into FrameInput, turning every per-frame read error into that
// item's fault (the file, frame and field named) instead of an exception.
#include "sepmon/io/recording.hpp"
#include "sepmon/monitor/frame_input.hpp"
#include "sepmon/monitor/frame_source.hpp"

namespace sepmon::monitor {

class RecordingSource : public FrameSource {
 public:
  RecordingSource(const io::Recording& recording, perception::OpenPoseReaderConfig openpose);
  const io::Rig& rig() const override { return recording_.rig(); }
  std::size_t size() const override { return recording_.numFrames(); }
  long frameNumber(std::size_t i) const override { return recording_.frames().at(i).frame; }
  double frameTime(std::size_t i) const override { return recording_.frames().at(i).t; }
  /// Row i of frames.csv into `out` (reusing its buffers).
  void read(std::size_t i, FrameInput& out) const override;

 private:
  const io::Recording& recording_;
  perception::OpenPoseReaderConfig openpose_;
};

}  // namespace sepmon::monitor
