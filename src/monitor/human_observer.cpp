#include "sepmon/monitor/human_observer.hpp"

#include <limits>
#include <sstream>

#include "sepmon/monitor/monitor_config.hpp"

namespace sepmon::monitor {

using perception::HumanObservation;
using perception::KeypointSource;
using perception::ViewObservation;

HumanObserverConfig humanObserverConfig(const MonitorConfig& c) {
  HumanObserverConfig o;
  o.lifting = c.lifting;
  o.triangulation = c.triangulation;
  o.tracker = c.tracker;
  o.use_keypoints3d = c.keypoint_source != KeypointSourceKind::kOpenPose2d;
  o.use_openpose2d = c.keypoint_source != KeypointSourceKind::kOpenPose3d;
  o.bone_length_check = c.bone_length_check;
  return o;
}

HumanObserver::HumanObserver(const std::vector<perception::Camera>& cameras,
                             const geometry::Skeleton& skeleton, HumanObserverConfig config)
    : cameras_(cameras),
      skeleton_(skeleton),
      config_(std::move(config)),
      lifter_(skeleton, config_.lifting),
      tracker_(config_.tracker),
      triangulator_(cameras_, skeleton_, config_.lifting, config_.triangulation) {}

void HumanObserver::collectViews(const std::vector<Detection>& group, int k,
                                 std::vector<ViewObservation>& views) const {
  views.clear();
  const auto kk = static_cast<std::size_t>(k);
  for (const Detection& d : group) {
    const perception::OpenPosePerson& p = *d.data;
    if (!p.has2d() || !p.valid2d[kk]) continue;
    if (p.confidence[kk] < config_.lifting.keypoint_noise.min_confidence) continue;
    ViewObservation v;
    v.camera = d.camera;
    v.pixel_px = p.pixel[kk];
    v.confidence = p.confidence[kk];
    v.sigma_px = config_.lifting.keypoint_noise.sigma(v.confidence);
    const auto& lifted = lifted_[static_cast<std::size_t>(d.camera)];
    if (static_cast<std::size_t>(d.person) < lifted.size() && !lifted[d.person].empty() &&
        lifted[d.person][kk].valid) {
      v.has_depth = true;
      v.p_lifted_world = lifted[d.person][kk].p_world;
      v.cov_lifted_world = lifted[d.person][kk].cov_world;
    }
    views.push_back(v);
  }
}

// The group's keypoints from PersonTriangulator: its 2D triangulation is the reference each
// depth camera's lifting uses (which surface is the keypoint's, how deep the joint centre is),
// which the unreferenced lifts of the association step do not have.
void HumanObserver::triangulateGroup(const FrameInput& frame, const std::vector<Detection>& group,
                                     HumanObservation& out) {
  group_people_.assign(cameras_.size(), nullptr);
  group_depth_.resize(cameras_.size());
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    const bool depth = c < frame.cameras.size() && frame.cameras[c].depth_ok;
    group_depth_[c] = depth ? frame.cameras[c].depth : cv::Mat();
  }
  for (const Detection& d : group) group_people_[static_cast<std::size_t>(d.camera)] = d.data;
  triangulator_.triangulate(group_people_, group_depth_, out);
  out.person_per_camera.assign(cameras_.size(), -1);
  for (const Detection& d : group)
    out.person_per_camera[static_cast<std::size_t>(d.camera)] = d.person;
  out.person_index = group.front().person;
}

double HumanObserver::associationScore(const std::vector<Detection>& group, const Detection& d) {
  std::vector<Detection> joined = group;
  joined.push_back(d);
  double chi2 = 0.0;
  int residuals = 0;
  for (int k = 0; k < skeleton_.numKeypoints(); ++k) {
    collectViews(joined, k, views_);
    int from_d = 0;
    for (const ViewObservation& v : views_) from_d += v.camera == d.camera;
    if (views_.size() < 2 || from_d == 0) continue;
    const perception::TriangulatedPoint t = perception::triangulateKeypoint(
        cameras_, views_, config_.triangulation, scratch_2d_, scratch_depth_);
    if (!t.valid) continue;
    chi2 += t.chi2;
    residuals += 2 * t.views_2d - 3;
  }
  if (residuals <= 0) return std::numeric_limits<double>::infinity();
  return chi2 / residuals;
}

bool usesKeypoints3d(const HumanObserverConfig& config, const FrameInput& frame) {
  if (!config.use_keypoints3d || !frame.keypoints3d) return false;
  if (!config.use_openpose2d) return true;
  for (const CameraInput& cam : frame.cameras)
    if (cam.openpose && cam.depth_ok) return false;
  return true;
}

int HumanObserver::observe(const FrameInput& frame, HumanObservation& out,
                           std::vector<std::string>& faults,
                           const perception::ConservationEstimator* lengths) {
  candidates_.clear();
  group_counts_.clear();
  counts_ = perception::RayConstraintCounts{};
  known_lengths_.clear();
  if (lengths != nullptr && config_.bone_length_check) lengths->knownLengths(known_lengths_);
  triangulator_.setKnownLengths(known_lengths_);
  const int n = skeleton_.numKeypoints();
  if (usesKeypoints3d(config_, frame)) {
    const auto& people = frame.keypoints3d->people;
    for (std::size_t j = 0; j < people.size(); ++j) {
      if (!people[j].has3d() || static_cast<int>(people[j].p3d.size()) != n) continue;
      HumanObservation h;
      h.reset(skeleton_.model(), n);
      h.person_index = static_cast<int>(j);
      const Mat3 cov = config_.sigma_3d * config_.sigma_3d * Mat3::Identity();
      for (int k = 0; k < n; ++k)
        if (people[j].valid3d[k])
          h.set(k, people[j].p3d[k], cov, 1.0, KeypointSource::kOpenPose3d, 0);
      candidates_.push_back(std::move(h));
    }
  } else if (config_.use_openpose2d) {
    lifted_.resize(cameras_.size());
    std::vector<Detection> detections;
    for (std::size_t c = 0; c < cameras_.size() && c < frame.cameras.size(); ++c) {
      const CameraInput& cam = frame.cameras[c];
      lifted_[c].clear();
      if (!cam.openpose) continue;
      if (cam.openpose->model != skeleton_.model()) {
        faults.push_back(cameras_[c].name + ": OpenPose model " + toString(cam.openpose->model) +
                         " does not match the rig's " + toString(skeleton_.model()));
        continue;
      }
      const auto& people = cam.openpose->people;
      lifted_[c].resize(people.size());
      for (std::size_t j = 0; j < people.size(); ++j) {
        if (!people[j].has2d()) continue;
        if (cam.depth_ok) lifter_.lift(cameras_[c], cam.depth, people[j], nullptr, lifted_[c][j]);
        detections.push_back({static_cast<int>(c), static_cast<int>(j), &people[j]});
      }
    }
    // Greedy association: each detection joins the group it triangulates best with.
    groups_.clear();
    for (const Detection& d : detections) {
      int best = -1;
      double best_score = config_.max_association_chi2;
      for (std::size_t g = 0; g < groups_.size(); ++g) {
        bool camera_taken = false;
        for (const Detection& m : groups_[g]) camera_taken |= m.camera == d.camera;
        if (camera_taken) continue;
        const double score = associationScore(groups_[g], d);
        if (score < best_score) best_score = score, best = static_cast<int>(g);
      }
      if (best >= 0)
        groups_[static_cast<std::size_t>(best)].push_back(d);
      else
        groups_.push_back({d});
    }
    for (const auto& group : groups_) {
      HumanObservation h;
      triangulateGroup(frame, group, h);
      candidates_.push_back(std::move(h));
      group_counts_.push_back(triangulator_.rayConstraintCounts());
    }
  }
  const perception::PersonSelection selection = tracker_.select(candidates_);
  if (selection.index >= 0) {
    out = candidates_[static_cast<std::size_t>(selection.index)];
    if (static_cast<std::size_t>(selection.index) < group_counts_.size())
      counts_ = group_counts_[static_cast<std::size_t>(selection.index)];
  } else {
    out.reset(skeleton_.model(), n);
  }
  out.selection_reason = selection.reason;
  return static_cast<int>(candidates_.size());
}

}  // namespace sepmon::monitor
