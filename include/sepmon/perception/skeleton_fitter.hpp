#pragma once
// Articulated skeleton fitting to a person's points (e.g. the foreground of a fused cloud):
// the body model's capsules hang on a kinematic tree of bones with per-person lengths; the
// fit minimises the points' distances to the capsule surfaces (robust, IRLS) plus priors,
// with Ceres, and re-associates points to capsules between solves (articulated ICP).
#include <limits>
#include <memory>
#include <vector>

#include "sepmon/common/types.hpp"
#include "sepmon/geometry/body_model.hpp"
#include "sepmon/perception/keypoints.hpp"

namespace sepmon::perception {

struct SkeletonFitterConfig {
  int icp_iterations = 4;              // re-association rounds per frame
  int solver_iterations = 8;           // Levenberg–Marquardt iterations per round
  int max_points = 3000;               // the input is subsampled to at most this many points
  double point_sigma_m = 0.01;         // nominal std of a point's distance to its surface
  double huber_m = 0.02;               // IRLS Huber threshold of the point residuals
  double max_point_distance_m = 0.10;  // points farther from every surface are not the body's
  double temporal_sigma_m = 0.05;      // prior: a keypoint near its last position (per axis)
  double hidden_sigma_m = 0.01;        // a bone whose end's capsules hold no points keeps its
  int min_support_points = 30;         // last direction (sigma at its end), growing to
                                       // temporal_sigma_m at this many points
  double length_sigma_m = 0.03;        // prior: a bone near its initial length
  double symmetry_sigma_m = 0.01;      // prior: left and right bones equally long
  int length_frames = 30;              // lengths adapt for this many frames, then stay fixed
  double joint_limit_deg = 165.0;      // max angle between a bone and its parent bone
  double limit_sigma = 0.02;           // penalty scale of a limit violation (cosine units)
  bool constant_velocity = true;       // predict from the last two frames
  double floor_z_m = -std::numeric_limits<double>::infinity();  // no keypoint below (world z)
  double floor_sigma_m = 0.01;  // penalty scale of a keypoint below the floor
  // Feet (heel and big toe keypoints, where the skeleton has them), with a finite floor_z_m:
  // a sole keypoint whose capsules hold fewer than min_support_points points is in stance on
  // the floor, at sole_height_m
  // above it (BODY_25's heel and toe keypoints lie on the sole) with sole_sigma_m; the
  // swing foot of a walker rises 0.1-0.2 m and is then seen above the floor's noise band.
  double sole_height_m = 0.01;
  double sole_sigma_m = 0.03;
  // A foot points where the body faces (the horizontal normal of the hip line): each
  // component of the foot bones' unit directions (ankle -> heel, heel -> toe) has this sigma
  // about the standing pose's, turned to the hips (about 20 deg; natural toe-out is 5-15).
  double foot_heading_sigma = 0.35;
};

/// Fits the body model frame by frame. Build once per person; fit() per frame.
class SkeletonFitter {
 public:
  explicit SkeletonFitter(const geometry::Skeleton& skeleton, SkeletonFitterConfig config = {});
  ~SkeletonFitter();
  SkeletonFitter(SkeletonFitter&&) noexcept;
  SkeletonFitter& operator=(SkeletonFitter&&) noexcept;

  /// Fits to `points_world` (the person's points, m). Initialised from the previous frame;
  /// `init` (e.g. keypoints lifted from 2D) is used when there is none (first frame, after
  /// reset()) and then also sets the bone lengths to start from. Throws std::invalid_argument
  /// without either, or when init's model or count differ from the skeleton. The output has
  /// valid keypoints for every keypoint on a bone, source kFitted, and a residual-based
  /// covariance: the Gauss–Newton covariance (JᵀJ)⁻¹ of the fit, scaled by the points'
  /// reduced chi-square when that exceeds 1.
  const HumanObservation& fit(const std::vector<Vec3>& points_world,
                              const HumanObservation* init = nullptr);
  /// Moves the tracked pose to `pose` (root positions and bone directions; the person's bone
  /// lengths stay), e.g. after a lost limb was found again; the next fit() starts from it.
  /// Throws std::logic_error before the first fit, std::invalid_argument for a pose of
  /// another skeleton.
  void reseat(const HumanObservation& pose);
  /// Bones ending at the keypoints marked true are not pulled to rest while hidden, in this
  /// and later fits until changed (e.g. a limb at the robot, whose points the self-filter
  /// removes: it is hidden there, not at rest). An empty vector clears it.
  void setRestExempt(const std::vector<bool>& keypoints);
  void reset();
  bool initialised() const;
  /// The person's bone lengths (m) by keypoint: the bone from its parent; 0 for roots.
  const std::vector<double>& boneLengths() const;
  /// RMS point-to-surface distance (m) of the inliers in the last fit.
  double lastRmsResidual() const;
  /// Points used (associated to a capsule) in the last fit.
  int lastInliers() const;

  struct Impl;  // opaque: Ceres stays out of this header

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace sepmon::perception
