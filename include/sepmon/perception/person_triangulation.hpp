#pragma once
// One person's 3D keypoints from its detections in several calibrated cameras, with depth
// where a camera has it: the 2D views are triangulated first; that skeleton is the reference
// each depth camera's lifting uses (it says which depth surface belongs to the keypoint and
// how far the joint centre lies behind it); then every keypoint takes its best evidence
// (triangulateKeypoint: 2D views fused with the consistent depths, or one lifted point).
#include <opencv2/core/mat.hpp>
#include <vector>

#include "sepmon/geometry/body_model.hpp"
#include "sepmon/perception/camera.hpp"
#include "sepmon/perception/keypoint_lifting.hpp"
#include "sepmon/perception/keypoints.hpp"
#include "sepmon/perception/openpose_reader.hpp"
#include "sepmon/perception/ray_length_constraint.hpp"
#include "sepmon/perception/triangulation.hpp"

namespace sepmon::perception {

/// What the bone-length check did to the one-camera keypoints of the last triangulate().
struct RayConstraintCounts {
  int checked = 0;     // one-camera keypoints with at least one anchor
  int consistent = 0;  // depth and bones agree: placed by both (source kConstrained)
  int moved = 0;       // depth from something in front: placed by the bones (kConstrained)
  int rejected = 0;    // removed
};

/// Build once per rig; triangulate() per person and frame (reuses its buffers).
class PersonTriangulator {
 public:
  PersonTriangulator(std::vector<Camera> cameras, const geometry::Skeleton& skeleton,
                     LiftingConfig lifting = {}, TriangulationConfig triangulation = {});

  /// `people[c]`: the person's detection in camera c (nullptr: not seen there); `depth[c]`:
  /// camera c's depth image (empty, or a 2D-only camera: none; `depth` may be empty). Writes
  /// every keypoint with its covariance into `out` (person_per_camera not set). Throws
  /// std::invalid_argument when the sizes do not match the rig or a detection's keypoint
  /// count does not match the skeleton.
  void triangulate(const std::vector<const OpenPosePerson*>& people,
                   const std::vector<cv::Mat>& depth, HumanObservation& out);

  /// Known keypoint distances (bones, rigid pairs; e.g. ConservationEstimator::knownLengths)
  /// for the following triangulate() calls: a keypoint lifted from one camera only is checked
  /// against its multi-view neighbours at these distances (ray_length_constraint.hpp). Empty:
  /// no check.
  void setKnownLengths(const std::vector<KnownLength>& lengths) { known_lengths_ = lengths; }
  const RayConstraintCounts& rayConstraintCounts() const { return counts_; }

  const std::vector<Camera>& cameras() const { return cameras_; }
  const KeypointLifter& lifter() const { return lifter_; }

 private:
  void collect(const std::vector<const OpenPosePerson*>& people, int k, bool with_depth);
  void solve(const std::vector<const OpenPosePerson*>& people, bool with_depth,
             HumanObservation& out);
  void constrainOneCameraKeypoints(HumanObservation& out);
  void constrainPass(HumanObservation& out);

  std::vector<Camera> cameras_;
  geometry::Skeleton skeleton_;
  KeypointLifter lifter_;
  TriangulationConfig triangulation_;
  HumanObservation reference_;
  std::vector<std::vector<LiftedKeypoint>> lifted_;  // per camera
  std::vector<ViewObservation> views_;
  std::vector<bool> scratch_2d_, scratch_depth_;
  std::vector<int> lift_camera_;  // per keypoint: the camera of a one-camera estimate, or -1
  std::vector<KnownLength> known_lengths_;
  RayConstraintConfig ray_config_;
  std::vector<RayAnchor> anchors_;
  RayConstraintCounts counts_;
};

}  // namespace sepmon::perception
