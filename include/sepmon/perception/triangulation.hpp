#pragma once
// Multi-view triangulation of one keypoint: linear DLT, then Gauss–Newton on the reprojection
// errors weighted by the 2D pixel noise, fused with the depth-lifted estimates that agree with
// the 2D evidence. The covariance is the inverse of the Gauss–Newton normal matrix.
#include <vector>

#include "sepmon/common/types.hpp"
#include "sepmon/perception/camera.hpp"
#include "sepmon/perception/keypoints.hpp"

namespace sepmon::perception {

/// The evidence of one camera for one keypoint. A camera with depth contributes its 2D
/// detection and, separately, the joint centre's depth along its optical axis: the lifted
/// point's lateral position comes from the same pixel, so fusing the whole lifted point
/// with the 2D residual would count that pixel twice.
struct ViewObservation {
  int camera = -1;               // index into the cameras
  Vec2 pixel_px = Vec2::Zero();  // 2D detection (distorted image)
  double sigma_px = 1.0;         // its standard deviation per axis (from the confidence)
  double confidence = 1.0;
  bool has_depth = false;                // a lifted estimate from this camera's depth
  double depth_m = 0.0;                  // joint-centre z in this camera's frame
  double sigma_depth_m = 0.0;            // its standard deviation; 0: both from the lifted point
  Vec3 p_lifted_world = Vec3::Zero();    // the lifted point (used alone when the 2D views
  Mat3 cov_lifted_world = Mat3::Zero();  // cannot be triangulated) and its covariance
};

struct TriangulationConfig {
  int max_iterations = 10;
  double step_tolerance_m = 1e-7;
  // Consistency gates (chi-square quantiles): 2D views whose reprojection error is larger are
  // dropped (with three or more views), depth estimates further from the 2D solution are not
  // fused, and two views whose rays miss each other are inconsistent. The depth gate is at
  // 95 %, not 99.9 %: a lifted depth errs with a heavy tail (the window found part of another
  // surface), and the depths that pass a wide gate pull the fused point with a covariance
  // that does not show it; dropping a good depth costs only precision (docs/keypoints.md).
  double gate_2d = 13.82;      // chi2(2), 99.9 %
  double gate_depth = 3.84;    // chi2(1), 95 %, on a camera's depth; chi2(3) = 16.27 between two
  double gate_lifted = 16.27;  // lifted points
  double gate_pair = 10.83;    // chi2(1)
  bool use_depth = true;       // fuse lifted depth estimates when available
};

struct TriangulatedPoint {
  Vec3 p_world = Vec3::Zero();
  Mat3 cov_world = Mat3::Zero();
  bool valid = false;
  KeypointSource source = KeypointSource::kNone;
  int views_2d = 0;    // 2D views used
  int depth_used = 0;  // depth estimates fused
  int camera = -1;     // the camera of a one-camera estimate (one lifted point), else -1
  double chi2 = 0.0;   // weighted squared residual at the solution
  double confidence = 0.0;
};

/// Linear (DLT) triangulation from undistorted normalised coordinates of >= 2 views, solved by
/// SVD. False when fewer than two views or the point lands behind a camera.
bool triangulateDlt(const std::vector<Camera>& cameras, const std::vector<ViewObservation>& views,
                    Vec3* p_world);

/// Gauss–Newton refinement of p on the 2D views with use_2d[i] and the depths with
/// use_depth[i] (or, with `lifted_points`, the whole lifted points instead of the depths);
/// false when it fails (singular, behind a camera). On success sets p, its covariance
/// (J^T W J)^-1 and the chi2.
bool refineKeypoint(const std::vector<Camera>& cameras, const std::vector<ViewObservation>& views,
                    const std::vector<bool>& use_2d, const std::vector<bool>& use_depth,
                    const TriangulationConfig& config, Vec3* p_world, Mat3* cov_world, double* chi2,
                    bool lifted_points = false);

/// The best estimate of one keypoint from all its evidence: two or more consistent 2D views
/// are triangulated and fused with the depth estimates that agree with them; a single view
/// with depth is its lifted point; a single 2D-only view gives no estimate.
/// `scratch_2d`/`scratch_depth` are reused storage.
TriangulatedPoint triangulateKeypoint(const std::vector<Camera>& cameras,
                                      const std::vector<ViewObservation>& views,
                                      const TriangulationConfig& config,
                                      std::vector<bool>& scratch_2d,
                                      std::vector<bool>& scratch_depth);

}  // namespace sepmon::perception
