#pragma once
// Initialisation of the skeleton fitter from a person's points alone (no 2D keypoints): a
// standing pose scaled to the points' height (anthropometric proportions of the stature),
// placed at their trunk's centroid, turned to the heading whose rigid robust residual is
// lowest (the trunk's breadth fixes the axis). The facing sign (and the arms' pose) are
// ambiguous from the points: each limb's swing and bend are searched rigidly per
// facing, then every hypothesis is fitted for a few articulated-ICP rounds
// and the one with the lowest robust residual (plus a penalty per violated anatomical cue:
// toes, nose and knees forward) wins.
#include <optional>
#include <string>
#include <vector>

#include "sepmon/common/types.hpp"
#include "sepmon/geometry/body_model.hpp"
#include "sepmon/perception/keypoints.hpp"
#include "sepmon/perception/skeleton_fitter.hpp"

namespace sepmon::perception {

struct SkeletonInitConfig {
  double floor_z_m = 0.0;           // world height of the floor (world z up)
  double min_height_m = 0.9;        // points lower than this are no standing person
  double max_height_m = 2.3;        // ... higher than this neither
  double max_foot_height_m = 0.25;  // the lowest points higher: not a whole person on the floor
  int min_points = 60;              // fewer points: no initialisation
  int max_points = 1500;            // the hypotheses are fitted to at most this many points
  int icp_rounds = 3;               // articulated-ICP rounds per hypothesis
  double residual_cap_m = 0.05;     // robust score: point distances capped here
  double cue_penalty_m = 0.01;      // added to the score per violated anatomical cue
  int yaw_steps = 36;               // headings scored rigidly before the fits
  int headings = 2;                 // the best distinct ones fitted, each in both facings
};

/// A standing person's keypoints (world frame, m): stature `height_m`, feet on the floor
/// point `floor_xy` (MidHip above it), facing `yaw_rad` about world z (0 = +x), both arms
/// flexed forward by `arm_flexion_rad` (0 = hanging). Proportions of the stature after
/// Drillis & Contini as tabulated in D. A. Winter, "Biomechanics and Motor Control of Human
/// Movement" (4th ed., 2009), Fig. 4.1; keypoints the table does not place stay invalid.
/// Source kFitted, covariance (0.05 H)² per axis (a guess, not a measurement).
void standingPose(const geometry::Skeleton& skeleton, double height_m, const Vec3& floor_point,
                  double yaw_rad, double arm_flexion_rad, HumanObservation& out);

struct SkeletonInitResult {
  HumanObservation keypoints;  // the best hypothesis after its fit: SkeletonFitter's init
  double height_m = 0.0;       // stature estimated from the points
  double yaw_rad = 0.0;        // facing of the chosen hypothesis before its fit
  double score_m = 0.0;        // its robust RMS residual plus cue penalties
  int cue_violations = 0;
  int hypotheses = 0;       // hypotheses tried
  std::string description;  // e.g. "yaw 93 deg, arms hanging, 2 of 8 ..."
};

/// Built once per skeleton; initialise() per (re-)initialisation.
class SkeletonInitialiser {
 public:
  /// `fitter` is the tracking fitter's configuration (the hypotheses are fitted with it,
  /// icp_rounds rounds each). Throws std::invalid_argument on a bad config.
  explicit SkeletonInitialiser(const geometry::Skeleton& skeleton, SkeletonInitConfig config = {},
                               SkeletonFitterConfig fitter = {});

  /// Initialises from `points_world` (one person's points, world frame, z up). Returns false
  /// (and says why in out.description) when the points cannot be a standing person: too few,
  /// too low or too high.
  /// `travel` (optional): the person's horizontal direction of travel, when it is known to
  /// walk; a hypothesis facing away from it counts one violated cue.
  bool initialise(const std::vector<Vec3>& points_world, SkeletonInitResult& out,
                  const Vec2* travel = nullptr);

  /// Limbs for refineLimbs(): bit i = right arm, left arm, right leg, left leg.
  static constexpr unsigned kRightArm = 1, kLeftArm = 2, kRightLeg = 4, kLeftLeg = 8;
  static constexpr unsigned kAllLimbs = 15;
  /// Re-places the limbs in `limb_mask` of `pose` on `points_world` as initialise() does (each
  /// limb's swing and bend searched rigidly in the body's sagittal plane, from the hips' or
  /// shoulders' heading), e.g. a leg the tracking fit has lost. Returns false (pose unchanged)
  /// without a heading or points. Throws std::invalid_argument for another skeleton's pose.
  bool refineLimbs(const std::vector<Vec3>& points_world, unsigned limb_mask,
                   HumanObservation& pose);

  /// The score initialise() ranks hypotheses by (m: robust RMS residual of the points to
  /// `pose`'s capsules plus cue penalties), e.g. to compare a tracked pose with a fresh init;
  /// `travel` as for initialise().
  double score(const std::vector<Vec3>& points_world, const HumanObservation& pose,
               const Vec2* travel = nullptr);

  const SkeletonInitConfig& config() const { return config_; }

 private:
  double robustRms(const HumanObservation& pose);
  void searchLimbs(double yaw, HumanObservation& pose, unsigned limb_mask);
  void subsample(const std::vector<Vec3>& points_world);
  double score(const HumanObservation& fit, int* violations);
  bool initialiseFrom(const std::vector<Vec3>& points_world, SkeletonInitResult& out);
  std::optional<Vec2> heading_hint_;  // the travel direction (unit) initialise() was given
  geometry::Skeleton skeleton_;
  SkeletonInitConfig config_;
  SkeletonFitter fitter_;
  std::vector<Vec3> points_;  // subsample
  std::vector<double> base_;  // per point: distance to the body without the limb searched
  std::vector<geometry::Capsule> limb_caps_;
  struct LimbCandidate {
    double ss, swing, bend;  // capped sum of squares; the placement (deg)
  };
  std::vector<LimbCandidate> candidates_;
  HumanObservation hypothesis_;
  geometry::HumanCapsules capsules_;
};

}  // namespace sepmon::perception
