#pragma once
// 3D keypoints from one camera: a 2D keypoint plus the depth image around it. The depth pixel
// lies on the body surface; the joint centre is deeper along the ray (DESIGN.md §6), so the
// lifter adds the surface→centre offset of the body model's capsules and counts its residual
// in the Type A covariance.
#include <opencv2/core/mat.hpp>
#include <vector>

#include "sepmon/common/types.hpp"
#include "sepmon/geometry/body_model.hpp"
#include "sepmon/perception/camera.hpp"
#include "sepmon/perception/keypoints.hpp"
#include "sepmon/perception/openpose_reader.hpp"

namespace sepmon::perception {

/// Pixel noise of the 2D keypoint detector: sigma(c) = sigma_px / sqrt(max(c, confidence_floor)),
/// so a detection of confidence c weighs like c detections of confidence 1.
struct KeypointNoiseModel {
  double sigma_px = 2.0;          // px, at confidence 1
  double confidence_floor = 0.1;  // keeps sigma finite for weak detections
  double min_confidence = 0.05;   // detections below are ignored
  double sigma(double confidence) const;
};

struct LiftingConfig {
  int window_radius_px = 2;           // 0..3: depth samples in the (2r+1)² window
  double cluster_gap_m = 0.04;        // sorted depths further apart than max(this, 3 sigma_z) are
                                      // different surfaces (body vs background)
  double min_cluster_fraction = 0.2;  // the nearest surface holding this share of valid samples
  int min_samples = 3;                // fewer valid depth samples: no depth for this keypoint
  // Depth noise of neighbouring pixels: true = correlated (stereo matching windows; the window's
  // median is as noisy as one pixel); false = independent (median error sigma_z·1.25/sqrt(n)).
  bool correlated_depth_noise = true;
  double offset_residual_fraction = 0.25;  // sigma of the surface→centre offset / the offset
  int offset_passes = 2;                   // self-consistent offset passes without a reference
  KeypointNoiseModel keypoint_noise;
};

/// A keypoint lifted from one camera: the joint centre, its covariance and the evidence.
struct LiftedKeypoint {
  Vec3 p_world = Vec3::Zero();    // m, joint centre
  Mat3 cov_world = Mat3::Zero();  // m², Type A
  Vec2 pixel_px = Vec2::Zero();   // the 2D detection
  double sigma_px = 0.0;          // its pixel noise
  double confidence = 0.0;
  double surface_depth_m = 0.0;  // z of the sampled surface, camera frame
  double centre_depth_m = 0.0;   // z of the joint centre, camera frame
  double sigma_depth_m = 0.0;    // standard deviation of centre_depth_m
  double offset_m = 0.0;         // surface→centre distance along the ray
  bool has_2d = false;           // a 2D detection above min_confidence
  bool valid = false;            // has_2d and a depth: p_world is set
  bool occluded = false;         // another segment lies in front of this keypoint's own
};

/// The part [t_near, t_far] of the ray origin + t·dir (dir unit) inside `capsule`; false when
/// the ray's line misses it. t may be negative (behind the origin).
bool intersectRayCapsule(const Vec3& origin, const Vec3& dir, const geometry::Capsule& capsule,
                         double* t_near, double* t_far);

/// The surface depth found around a pixel.
struct SurfaceDepth {
  double depth_m = 0.0;         // camera z (m): median of the samples used
  int samples = 0;              // samples used (0: no depth)
  double spread_m = 0.0;        // their robust spread 1.4826·MAD: more than the sensor noise
                                // means structure or another surface inside the window
  double slope_m_per_px = 0.0;  // |∇z| of a plane fitted to them: a pixel error of the
                                // keypoint moves the sampled depth by this much per pixel
};

/// Robust depth of a surface around `pixel_px`: the median of one set of the valid depths in
/// the window (robust to holes and to the other side of a depth edge). With
/// `expected_depth_m` > 0 the samples within max(cluster_gap_m, 3 sigma_z) of it (too few:
/// none, the expected surface is hidden there); else the cluster nearest to the camera.
/// `depth` is CV_16UC1 (units of depth_scale) or CV_32FC1 (m); 0 and values outside
/// [noise.min_range, noise.max_range] are no data. False when no depth is found. `scratch` is
/// reused storage; `extra_band_m` widens the band around an expected depth.
bool robustSurfaceDepth(const cv::Mat& depth, double depth_scale, const DepthNoiseModel& noise,
                        double fx, const Vec2& pixel_px, const LiftingConfig& config,
                        double expected_depth_m, std::vector<double>& scratch, SurfaceDepth* out,
                        double extra_band_m = 0.0);

/// Variance (m², camera z) of `surface.depth_m` as the depth of the surface at its pixel,
/// given the sensor's per-pixel noise `sigma_pixel_m` there. Correlated noise: one pixel's
/// variance plus the spread beyond it. Independent noise: the median's efficiency
/// (π/2)·σ²/n, with σ the larger of the sensor noise and the window's spread while that spread
/// is within the one-sided 95 % sampling bound of the noise; beyond it the excess spread
/// counts in full (structure that biases the median). `surface.samples` > 0.
double surfaceDepthVariance(const SurfaceDepth& surface, double sigma_pixel_m,
                            bool correlated_noise);

/// Lifts people's 2D keypoints with one camera's depth. Build once per skeleton; lift() per
/// camera and frame (no allocation after the first call).
class KeypointLifter {
 public:
  explicit KeypointLifter(const geometry::Skeleton& skeleton, LiftingConfig config = {});

  /// Lifts `person` (2D, in `camera`'s image) with `depth`. With a `reference` (world
  /// keypoints, e.g. a 2D triangulation), its capsules give the surface→centre offsets and the
  /// expected surface depth, which picks the depth cluster (so a limb in front of an edge
  /// does not capture the keypoint); otherwise the nearest cluster is taken and the offsets
  /// come from the lifted points themselves (`offset_passes` passes, starting from each
  /// keypoint's largest segment radius). Throws std::invalid_argument when the person's
  /// keypoint count does not match the skeleton.
  void lift(const Camera& camera, const cv::Mat& depth, const OpenPosePerson& person,
            const HumanObservation* reference, std::vector<LiftedKeypoint>& out);

  const geometry::Skeleton& skeleton() const { return skeleton_; }
  const LiftingConfig& config() const { return config_; }
  /// Largest radius of the segments at each keypoint (m; 0 for keypoints on no segment).
  const std::vector<double>& keypointRadius() const { return radius_; }

 private:
  // True when segment s's capsule contains keypoint k's centre (an extension only its b).
  static bool touches(const geometry::Segment& s, int k);
  // Surface→centre offset of keypoint k seen from `origin`: the first surface on the ray to
  // k's centre, of capsules_ (built from centres p/ok) and of k's own end cap (radius_[k]).
  // *sigma_m: when another part's surface comes first and `cov` (the centres' covariances) is
  // given, the offset's standard deviation from that part's and k's positions along the ray.
  double surfaceOffset(int k, const Vec3& origin, const std::vector<Vec3>& p,
                       const std::vector<bool>& ok, const std::vector<Mat3>* cov, bool* occluded,
                       double* sigma_m) const;
  void compose(const Camera& camera, const Vec2& xn, const SurfaceDepth& surface, double offset,
               LiftedKeypoint& out, double offset_sigma_min = 0.0,
               double offset_sigma_geometry = 0.0) const;
  // The keypoint nearest to k along the segments (<= 2 hops) that `valid` has; -1: none.
  int nearestReferenced(int k, const std::vector<bool>& valid, int* hops) const;

  geometry::Skeleton skeleton_;
  LiftingConfig config_;
  std::vector<double> radius_;
  std::vector<std::vector<int>> neighbours_;  // keypoints sharing a segment
  mutable std::vector<int> bfs_, bfs_queue_;
  std::vector<double> scratch_;
  geometry::HumanCapsules capsules_;
  std::vector<Vec3> centres_;
  std::vector<bool> centre_ok_;
  std::vector<Mat3> centre_cov_;
  std::vector<Vec2> xn_;
  std::vector<SurfaceDepth> surface_;
};

}  // namespace sepmon::perception
