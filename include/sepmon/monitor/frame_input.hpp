#pragma once
// What the monitor receives for one frame. Every item carries its own fault: a source never
// throws for one bad frame, it fills the fault and the monitor makes that frame UNKNOWN.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sepmon/common/types.hpp"
#include "sepmon/perception/cloud_fusion.hpp"
#include "sepmon/perception/openpose_reader.hpp"

namespace sepmon::monitor {

struct CameraInput {
  cv::Mat depth;  // CV_16UC1 of the camera's size when depth_ok
  bool depth_ok = false;
  std::string depth_fault;  // why there is no usable depth ("" = none expected, 2D-only)
  std::optional<perception::OpenPoseFrame> openpose;  // the camera's 2D detections
  std::string openpose_fault;
  double t = -1.0;  // s, the camera's frame time (< 0: not recorded)
};

struct FrameInput {
  long frame = 0;
  double t = 0.0;                    // s
  std::vector<CameraInput> cameras;  // rig order
  std::optional<perception::OpenPoseFrame> keypoints3d;
  std::string keypoints3d_fault;
  VecX q;
  bool q_ok = false;
  std::string q_fault;
  std::vector<std::string> faults;  // other faults of the frame (e.g. injected, out of order)
  // A prepared world-frame cloud (e.g. a PCD sequence): the monitor uses it instead of fusing
  // the depth images (the cameras' depth is then not expected); a camera kMissing in its
  // status is that camera's dropout. cloud_fault: why the frame's cloud could not be read.
  std::shared_ptr<const perception::FusedCloud> cloud;
  std::string cloud_fault;
};

}  // namespace sepmon::monitor
