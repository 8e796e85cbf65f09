#pragma once
// From one frame's detections to the person of interest with Type A covariances: every
// camera's OpenPose people lifted with that camera's depth, associated across cameras by the
// consistency of a joint triangulation, triangulated per keypoint with all their evidence,
// and the person of interest chosen by the tracker. OpenPose 3D files are taken as they are.
#include <string>
#include <vector>

#include "sepmon/monitor/frame_input.hpp"
#include "sepmon/perception/camera.hpp"
#include "sepmon/perception/conservation_estimator.hpp"
#include "sepmon/perception/keypoint_lifting.hpp"
#include "sepmon/perception/person_tracker.hpp"
#include "sepmon/perception/person_triangulation.hpp"
#include "sepmon/perception/triangulation.hpp"

namespace sepmon::monitor {

struct HumanObserverConfig {
  perception::LiftingConfig lifting;
  perception::TriangulationConfig triangulation;
  perception::PersonTrackerConfig tracker;
  bool use_keypoints3d = true;  // prefer an OpenPose 3D file when the frame has one
  bool use_openpose2d = true;
  bool bone_length_check = true;  // PersonTriangulator::setKnownLengths from the Type B estimator
  double sigma_3d = 0.01;         // m per axis: Type A of OpenPose 3D keypoints
  double max_association_chi2 = 6.0;  // mean χ² per 2D residual for two detections to match
};

struct MonitorConfig;
/// The observer settings of a monitor configuration (lifting, triangulation, tracker and
/// keypoints.source), so that every command sees the monitor's keypoints.
HumanObserverConfig humanObserverConfig(const MonitorConfig& config);

/// Whether the observer takes this frame's OpenPose 3D file rather than the cameras' 2D
/// detections. With both allowed (source auto), 2D detections from a camera with depth in
/// this frame win: lifting them carries the sensor model into every keypoint's covariance and
/// keeps keypoints that only one camera sees, which a multi-view 3D reconstruction drops.
bool usesKeypoints3d(const HumanObserverConfig& config, const FrameInput& frame);

class HumanObserver {
 public:
  HumanObserver(const std::vector<perception::Camera>& cameras, const geometry::Skeleton& skeleton,
                HumanObserverConfig config);

  /// The person of interest of the frame into `out` (out.valid all false when nobody);
  /// returns the number of candidate people. `faults` gets one line per unusable input.
  /// With `lengths` (the run's Type B estimator), keypoints that one camera alone lifted are
  /// checked against their multi-view neighbours' known bone lengths (PersonTriangulator).
  int observe(const FrameInput& frame, perception::HumanObservation& out,
              std::vector<std::string>& faults,
              const perception::ConservationEstimator* lengths = nullptr);
  /// What that check did in the chosen person's group (zero counts without `lengths`).
  const perception::RayConstraintCounts& rayConstraintCounts() const { return counts_; }

  const std::vector<perception::HumanObservation>& candidates() const { return candidates_; }

 private:
  struct Detection {
    int camera = -1;
    int person = -1;
    const perception::OpenPosePerson* data = nullptr;
  };
  void collectViews(const std::vector<Detection>& group, int k,
                    std::vector<perception::ViewObservation>& views) const;
  void triangulateGroup(const FrameInput& frame, const std::vector<Detection>& group,
                        perception::HumanObservation& out);
  double associationScore(const std::vector<Detection>& group, const Detection& d);

  std::vector<perception::Camera> cameras_;
  geometry::Skeleton skeleton_;
  HumanObserverConfig config_;
  perception::KeypointLifter lifter_;
  perception::PersonTracker tracker_;
  perception::PersonTriangulator triangulator_;  // a group's keypoints (referenced lifting)
  // Workspace: lifted keypoints per (camera, person).
  std::vector<std::vector<std::vector<perception::LiftedKeypoint>>> lifted_;
  std::vector<std::vector<Detection>> groups_;
  std::vector<perception::HumanObservation> candidates_;
  std::vector<perception::ViewObservation> views_;
  std::vector<const perception::OpenPosePerson*> group_people_;
  std::vector<cv::Mat> group_depth_;  // headers of the frame's depth images
  std::vector<bool> scratch_2d_, scratch_depth_;
  std::vector<perception::KnownLength> known_lengths_;
  std::vector<perception::RayConstraintCounts> group_counts_;  // per candidate
  perception::RayConstraintCounts counts_;
};

}  // namespace sepmon::monitor
