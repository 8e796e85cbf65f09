#pragma once
// The 3D keypoints of one person in one frame, each with its covariance (world frame, m):
// the common output of lifting, triangulation, OpenPose 3D input and the skeleton fitter.
#include <cstdint>
#include <string>
#include <vector>

#include "sepmon/common/types.hpp"
#include "sepmon/geometry/body_model.hpp"

namespace sepmon::perception {

/// The evidence a keypoint's 3D estimate rests on.
enum class KeypointSource : std::uint8_t {
  kNone,          // no estimate (invalid)
  kLifted,        // one camera: 2D keypoint + depth image
  kTriangulated,  // two or more cameras, 2D only
  kFused,         // two or more cameras, 2D and depth
  kOpenPose3d,    // an OpenPose 3D file
  kFitted,        // the skeleton fitter on a point cloud
  kConstrained,   // one camera's ray, placed by known bone lengths (ray_length_constraint.hpp)
};
const char* toString(KeypointSource source);

/// One person's keypoints in one frame. Invalid keypoints have p_world = NaN and a zero
/// covariance; never read them as positions.
struct HumanObservation {
  geometry::PoseModel model = geometry::PoseModel::kBody25;
  std::vector<Vec3> p_world;  // m, world frame
  std::vector<Mat3> cov;      // m², Type A (sensor model or fit residuals), world frame
  std::vector<bool> valid;
  std::vector<double> confidence;      // [0, 1], mean 2D confidence of the views used
  std::vector<KeypointSource> source;  // evidence per keypoint
  std::vector<int> views;              // cameras that contributed per keypoint
  // kConstrained keypoints: bit j set when keypoint j's known distance helped place it (those
  // lengths are not measurements; the Type B estimator skips them). At most 64 keypoints.
  std::vector<std::uint64_t> anchors;
  int person_index = -1;               // index in the first camera's (or the 3D file's) people
  std::vector<int> person_per_camera;  // index per camera, -1 where not seen
  std::string selection_reason;        // why this person was chosen (or why none was)

  /// Sets `num_keypoints` invalid keypoints of `model`; keeps the capacity (no allocation
  /// after the first frame).
  void reset(geometry::PoseModel pose_model, int num_keypoints);
  int numKeypoints() const { return static_cast<int>(p_world.size()); }
  int numValid() const;
  /// Marks keypoint k valid with its estimate.
  void set(int k, const Vec3& p, const Mat3& covariance, double conf, KeypointSource src,
           int num_views);
  /// Marks keypoint k invalid.
  void clear(int k);
};

}  // namespace sepmon::perception
