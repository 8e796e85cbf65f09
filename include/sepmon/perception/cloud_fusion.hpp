#pragma once
// Fusion of several depth cameras into one world-frame cloud, with the crop box and voxel grid
// of FilterConfig. Each point keeps the index of its source camera (its noise model).
#include <cstddef>
#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sepmon/perception/crop_voxel.hpp"
#include "sepmon/perception/depth_to_cloud.hpp"

namespace sepmon::perception {

enum class CameraFrameStatus {
  kOk,       // depth image used
  kMissing,  // no depth image this frame (dropout): the fused cloud is incomplete
  kNoDepth,  // a 2D-only camera: never has depth
};
const char* toString(CameraFrameStatus status);

/// One frame's fused cloud and how it was made.
struct FusedCloud {
  PointCloud cloud;                       // world frame, unorganised (or a PCD file's layout)
  std::vector<CameraFrameStatus> status;  // per camera, in rig order
  std::size_t valid_depth_pixels = 0;     // over all cameras, before crop and voxel grid
  std::size_t cropped_points = 0;         // after the crop box, before the voxel grid
  std::size_t masked_points = 0;          // of those, left out by the voxel grid's mask
  std::size_t skipped_points = 0;         // of those, never projected (the ray skip)
  /// True when every depth camera delivered its image; false = the frame is invalid evidence.
  bool complete() const;
  void clear();
};

/// Model: one DepthProjector per depth camera; workspace: the voxel grid and scratch cloud.
class CloudFuser {
 public:
  /// Throws sepmon::InputError on a bad camera, std::invalid_argument on a bad config or more
  /// than 254 cameras (indices must fit the 8-bit camera tag).
  CloudFuser(const std::vector<Camera>& cameras, FilterConfig config = {});

  std::size_t cameraCount() const { return cameras_.size(); }
  const Camera& camera(std::size_t i) const { return cameras_[i]; }
  /// Projector of camera i; nullptr for a 2D-only camera.
  const DepthProjector* projector(std::size_t i) const;
  const FilterConfig& config() const { return filter_.config(); }

  /// depth[i] is camera i's image (depth.size() == cameraCount()); an empty Mat marks a missing
  /// frame of that camera (status kMissing; the others are still fused). Throws
  /// sepmon::InputError naming the camera on a wrong image type or size. The cameras are
  /// projected in parallel (TBB); the result does not depend on the thread count.
  void fuse(const std::vector<cv::Mat>& depth, FusedCloud& out);
  /// Points in the mask's cells are left out of the voxel grid (CloudFilter::setMask). Call it
  /// again after changing the mask's cells (its keep box may change between frames).
  void setMask(const CellMask* mask);
  /// With a mask, skip before projecting them the pixels whose depth is known to put them in
  /// masked cells outside the keep box (default on). Per pixel the raw depths around the
  /// depth of the first frame fused with the mask (within 3 σ of the camera's depth noise
  /// there, at least 60 raw units) are checked one by one, with the same float computation as
  /// the projection, the crop box and the voxel grid use; a pixel is skipped when its depth
  /// lies in that verified interval and its ray misses the keep box (widened by 1 cm), or when
  /// its ray may reach the keep box but the grid's cell of its point lies outside it. The
  /// fused cloud is the same as without the skip, point for point.
  void setRaySkip(bool on);

 private:
  std::vector<Camera> cameras_;
  std::vector<std::optional<DepthProjector>> projectors_;
  CloudFilter filter_;
  void buildRaySkip(std::size_t i, const cv::Mat& depth);
  void keepRays(std::size_t i);

  std::vector<PointCloud> per_camera_;  // workspace, world frame, cropped
  std::vector<AppendCounts> counts_;
  bool ray_skip_ = true;
  std::vector<RaySkip> skip_;                    // per camera
  std::vector<const CellMask*> skip_built_for_;  // the mask camera i's intervals are for
};

}  // namespace sepmon::perception
