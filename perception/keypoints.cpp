#include "sepmon/perception/keypoints.hpp"

#include <algorithm>
#include <cassert>
#include <limits>

namespace sepmon::perception {

const char* toString(KeypointSource source) {
  switch (source) {
    case KeypointSource::kNone:
      return "none";
    case KeypointSource::kLifted:
      return "lifted";
    case KeypointSource::kTriangulated:
      return "triangulated";
    case KeypointSource::kFused:
      return "fused";
    case KeypointSource::kOpenPose3d:
      return "openpose3d";
    case KeypointSource::kFitted:
      return "fitted";
    case KeypointSource::kConstrained:
      return "constrained";
  }
  return "none";
}

void HumanObservation::reset(geometry::PoseModel pose_model, int num_keypoints) {
  assert(num_keypoints >= 0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  model = pose_model;
  const auto n = static_cast<std::size_t>(num_keypoints);
  p_world.assign(n, Vec3::Constant(nan));
  cov.assign(n, Mat3::Zero());
  valid.assign(n, false);
  confidence.assign(n, 0.0);
  source.assign(n, KeypointSource::kNone);
  views.assign(n, 0);
  anchors.assign(n, 0);
  person_index = -1;
  person_per_camera.clear();
  selection_reason.clear();
}

int HumanObservation::numValid() const {
  return static_cast<int>(std::count(valid.begin(), valid.end(), true));
}

void HumanObservation::set(int k, const Vec3& p, const Mat3& covariance, double conf,
                           KeypointSource src, int num_views) {
  assert(k >= 0 && k < numKeypoints());
  const auto i = static_cast<std::size_t>(k);
  p_world[i] = p;
  cov[i] = covariance;
  valid[i] = true;
  confidence[i] = conf;
  source[i] = src;
  views[i] = num_views;
  anchors[i] = 0;
}

void HumanObservation::clear(int k) {
  assert(k >= 0 && k < numKeypoints());
  const auto i = static_cast<std::size_t>(k);
  p_world[i] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  cov[i] = Mat3::Zero();
  valid[i] = false;
  confidence[i] = 0.0;
  source[i] = KeypointSource::kNone;
  views[i] = 0;
  anchors[i] = 0;
}

}  // namespace sepmon::perception
