#pragma once
// Conservative cloud distance d_cloud: per robot link, the minimum distance from its collision
// geometry to the foreground points, whatever they belong to (an unknown intruder counts).
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/perception/camera.hpp"
#include "sepmon/perception/link_point_distance.hpp"
#include "sepmon/perception/point_cloud.hpp"
#include "sepmon/perception/robot_self_filter.hpp"

namespace sepmon::perception {

struct CloudDistanceConfig {
  /// The self-filter that already removed the points near the robot (none: nothing removed).
  /// Points it removed may have been a person's: see LinkCloudDistance::near_filter.
  std::optional<SelfFilterConfig> self_filter = SelfFilterConfig{};
  /// m: a visible point this close to the removed region may continue, unseen, inside it.
  double contact_margin = 0.04;
  /// Occlusion (used when compute() gets the frame's DepthViews): a body part may hide behind
  /// a visible point, up to occlusion_depth (m) further along that point's camera ray, unless
  /// another camera sees through that space (its depth there is more than carve_sigmas *
  /// sigma_z beyond it). 0 = only the visible points count.
  double occlusion_depth = 0.3;
  double occlusion_step = 0.02;  // m, spacing of the samples along a hidden ray
  double carve_sigmas = 3.0;
};

/// The frame's depth images and their cameras (rig order, the points' camera tags), so that
/// d_cloud counts the space hidden behind the visible points.
struct DepthViews {
  const std::vector<Camera>* cameras = nullptr;
  const std::vector<cv::Mat>* depth = nullptr;  // CV_16UC1 per camera; empty = no image
};

struct LinkCloudDistance {
  int link = -1;  // index in model.links()
  /// m, conservative: 0 when near_filter (the person may reach into the removed region),
  /// else min(visible_distance, hidden_distance). +inf when there are no points.
  double distance = std::numeric_limits<double>::infinity();
  /// m, exact distance from the link's collision shapes to the nearest given point.
  double visible_distance = std::numeric_limits<double>::infinity();
  /// m, to the nearest space hidden behind a given point that no camera sees through (less
  /// half a sample step); +inf without DepthViews.
  double hidden_distance = std::numeric_limits<double>::infinity();
  Vec3 point = Vec3::Zero();    // that nearest point (world)
  std::size_t point_index = 0;  // its index in the input cloud
  bool near_filter =
      false;  // a point, or hidden space, within contact_margin of the removed region
};

struct CloudDistanceResult {
  std::vector<LinkCloudDistance> links;  // LinkPointDistance order (model.collisionLinks())
  double d_cloud = std::numeric_limits<double>::infinity();    // min of links[].distance
  double d_visible = std::numeric_limits<double>::infinity();  // min of links[].visible_distance
  int closest = -1;                   // index into links of d_cloud, -1 without points
  std::size_t points = 0;             // valid points considered
  std::size_t exact_evaluations = 0;  // point-to-shape evaluations (pruning statistics)
};

class CloudDistance {
 public:
  /// Throws std::invalid_argument on a negative contact margin or self-filter padding.
  CloudDistance(const geometry::RobotModel& model, CloudDistanceConfig config = {});

  const CloudDistanceConfig& config() const { return config_; }
  const LinkPointDistance& links() const { return links_; }

  /// d_cloud of `points_world` with the robot at `state` (forwardKinematics first). Exact
  /// point-to-shape distances; the links' bounding capsules (lower bounds) prune the points,
  /// so the visible distance equals the brute-force minimum. With `views`, the hidden space
  /// behind the points counts as well (CloudDistanceConfig::occlusion_depth). Throws
  /// std::invalid_argument when `views` does not match the points' camera tags. No
  /// allocation after warm-up.
  void compute(const geometry::RobotState& state, const PointCloud& points_world,
               CloudDistanceResult& out, const DepthViews* views = nullptr);

 private:
  CloudDistanceConfig config_;
  LinkPointDistance links_;
  std::vector<float> lower_;                                  // per point, one link at a time
  std::vector<std::pair<float, std::uint32_t>> candidates_;   // (lower bound, point index)
  std::vector<std::pair<float, std::uint32_t>> sort_buffer_;  // the radix sort's other half
  struct View {
    Eigen::Isometry3f T_camera_world;
    Vec3f origin;  // camera centre, world
    const Camera* camera = nullptr;
    const cv::Mat* depth = nullptr;  // nullptr: no image this frame
  };
  std::vector<View> views_;  // per camera, this frame
  bool carved(const Vec3f& x, std::size_t from_camera) const;
};

}  // namespace sepmon::perception
