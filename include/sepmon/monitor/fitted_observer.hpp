#pragma once
// Keypoints from the fused cloud alone (keypoints.source fitted, or auto without OpenPose):
// the person's cluster of the foreground goes to the skeleton fitter; the fitter is
// initialised from the cloud (SkeletonInitialiser) on the first frame and after a reset, and
// reset when the person cluster vanishes or the fit's residual says it has lost the person;
// re-initialised when the cluster has grown well beyond the part the init saw.
#include <string>
#include <vector>

#include "sepmon/geometry/body_model.hpp"
#include "sepmon/monitor/frame_input.hpp"
#include "sepmon/monitor/monitor_config.hpp"
#include "sepmon/perception/human_clusters.hpp"
#include "sepmon/perception/keypoints.hpp"
#include "sepmon/perception/robot_self_filter.hpp"
#include "sepmon/perception/skeleton_fitter.hpp"
#include "sepmon/perception/skeleton_init.hpp"

namespace sepmon::monitor {

/// Whether the frame's keypoints come from the skeleton fitter: always for source fitted; for
/// auto when the frame has no OpenPose input at all (no 2D file of any camera, no 3D file,
/// not even an unreadable one).
bool usesSkeletonFitter(KeypointSourceKind source, const FrameInput& frame);

class FittedObserver {
 public:
  FittedObserver(const geometry::Skeleton& skeleton, const MonitorConfig& config);

  /// The person's keypoints of this frame into `out` (all invalid when there is no fit; the
  /// reason in out.selection_reason and, for a lost fit, a line in `faults`). `foreground`
  /// is the cloud `clusters` was extracted from (its labels index it). Source kFitted, the
  /// fitter's residual-based covariance. `robot` (optional) is the self-filter that removed
  /// the points near the robot this frame: a limb whose end reaches into its region has lost
  /// its points there, not moved, and is not searched again.
  void observe(const perception::PointCloud& foreground, const perception::ClusterResult& clusters,
               perception::HumanObservation& out, std::vector<std::string>& faults,
               const perception::RobotSelfFilter* robot = nullptr);
  /// Forget the person (e.g. a gap in the frames); the next frame initialises from the cloud.
  void reset();
  bool tracking() const { return fitter_.initialised(); }
  /// Wall time (ms) of the last observe(): initialisation and fit.
  double lastFitMs() const { return fit_ms_; }
  /// RMS point-to-surface residual (m) of the last fit.
  double lastRms() const { return fitter_.lastRmsResidual(); }

 private:
  int chooseCluster(const perception::ClusterResult& clusters) const;
  geometry::Skeleton skeleton_;
  perception::SkeletonFitter fitter_;
  perception::SkeletonInitialiser init_;
  double lost_rms_;
  int max_points_;
  Vec3 last_centroid_ = Vec3::Zero();
  std::size_t init_points_ = 0;  // the person's points in the frame the fit started from
  double fit_ms_ = 0.0;
  std::vector<Vec3> points_;  // workspace: the person's points
  perception::SkeletonInitResult init_result_;
  // The person cluster's centroid in the last frames (a ring), for its direction of travel.
  std::vector<Vec3> centroids_;
  std::size_t centroid_count_ = 0;
  int opposed_frames_ = 0;  // consecutive frames the fit has faced away from the travel
  bool travel(Vec2& direction) const;
  std::vector<int> limb_ends_;          // wrist and ankle keypoints (-1 when absent)
  std::vector<int> limb_mids_;          // their elbows and knees
  std::vector<bool> rest_exempt_;       // workspace: bones at the robot, for the fitter
  perception::HumanObservation refit_;  // workspace: a fit with lost limbs re-placed
};

}  // namespace sepmon::monitor
