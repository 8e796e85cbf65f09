#pragma once
// The monitor's configuration (YAML, docs/formats.md "## Monitor configuration"): parsed once
// into plain structs with defaults; unknown keys and impossible values are errors naming the key.
#include <string>

#include "sepmon/monitor/pmu_engine.hpp"
#include "sepmon/monitor/safety.hpp"
#include "sepmon/perception/background_model.hpp"
#include "sepmon/perception/conservation_estimator.hpp"
#include "sepmon/perception/crop_voxel.hpp"
#include "sepmon/perception/human_clusters.hpp"
#include "sepmon/perception/keypoint_lifting.hpp"
#include "sepmon/perception/person_tracker.hpp"
#include "sepmon/perception/robot_self_filter.hpp"
#include "sepmon/perception/skeleton_fitter.hpp"
#include "sepmon/perception/skeleton_init.hpp"
#include "sepmon/perception/triangulation.hpp"

namespace sepmon::monitor {

/// Where the frame's keypoints come from.
enum class KeypointSourceKind {
  kAuto,        // OpenPose 3D file if present, else the cameras' OpenPose 2D (+ depth), else
                // (no OpenPose input at all in the frame) the skeleton fitter
  kOpenPose2d,  // per-camera 2D detections, lifted with depth and triangulated
  kOpenPose3d,  // keypoints3d/ files (world frame)
  kFitted,      // the skeleton fitter on the person's cluster of the fused cloud, always
};

struct EvidenceConfig {
  double max_camera_skew = 0.02;  // s: a camera's frame time further from the frame's is late
  double max_latency_ms = 50.0;   // --realtime: a frame processed later than this is stale
  int min_valid_keypoints = 6;    // fewer valid keypoints: the person is not observed
  double cloud_tolerance = 0.05;  // m: d_cloud this far below the interval's lower end overrides
  bool use_cloud = true;          // compute d_cloud from the depth images
};

struct MonitorConfig {
  SsmParameters safety;
  PmuOptions pmu;
  EvidenceConfig evidence;
  KeypointSourceKind keypoint_source = KeypointSourceKind::kAuto;
  bool bone_length_check = true;  // one-camera keypoints against known bone lengths
  perception::FilterConfig filter;
  perception::SelfFilterConfig self_filter;
  perception::BackgroundConfig background;
  perception::ClusterConfig clusters;
  perception::LiftingConfig lifting;
  perception::TriangulationConfig triangulation;
  perception::ConservationConfig conservation;
  perception::PersonTrackerConfig tracker;
  perception::SkeletonFitterConfig fitter;     // keypoints source fitted (or auto without OpenPose)
  perception::SkeletonInitConfig fitter_init;  // its initialisation from the cloud
  double fit_lost_rms = 0.06;  // m: a fit whose RMS point residual exceeds this is lost (reset)
  std::string background_map;  // a .bt to load instead of learning ("" = learn)
  /// The voxel grid skips the cells the background removes anyway (same foreground, faster;
  /// false = grid every point, the baseline of the benchmarks).
  bool mask_background_cells = true;
  /// With the mask, depth pixels verified to land in its cells are not even projected (same
  /// cloud, faster: perception::CloudFuser::setRaySkip).
  bool skip_masked_rays = true;
};

/// Defaults for a monitor run (no file).
MonitorConfig defaultMonitorConfig();
/// Reads a monitor configuration file over the defaults. Throws sepmon::InputError naming the
/// file and the key.
MonitorConfig readMonitorConfig(const std::string& path);
MonitorConfig parseMonitorConfig(const std::string& yaml_text, const std::string& source);

}  // namespace sepmon::monitor
