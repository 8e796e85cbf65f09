#pragma once
// Where the monitor's frames come from: a recording folder (RecordingSource) or one RealSense
// bag per camera (BagSource). A source never throws for one bad frame; it fills the faults.
#include <cstddef>

#include "sepmon/io/rig.hpp"
#include "sepmon/monitor/frame_input.hpp"

namespace sepmon::monitor {

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// The rig the frames belong to (cameras in the order of FrameInput::cameras).
  virtual const io::Rig& rig() const = 0;
  virtual std::size_t size() const = 0;
  /// Frame number and time (s) of frame i without reading it.
  virtual long frameNumber(std::size_t i) const = 0;
  virtual double frameTime(std::size_t i) const = 0;
  /// Frame i into `out` (reusing its buffers).
  virtual void read(std::size_t i, FrameInput& out) const = 0;
};

}  // namespace sepmon::monitor
