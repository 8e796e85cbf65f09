#include "sepmon/perception/person_triangulation.hpp"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace sepmon::perception {
namespace {

constexpr int kConstraintPasses = 3;  // chains of one-camera keypoints: knee → ankle → heel

}  // namespace

PersonTriangulator::PersonTriangulator(std::vector<Camera> cameras,
                                       const geometry::Skeleton& skeleton, LiftingConfig lifting,
                                       TriangulationConfig triangulation)
    : cameras_(std::move(cameras)),
      skeleton_(skeleton),
      lifter_(skeleton, lifting),
      triangulation_(triangulation),
      lifted_(cameras_.size()) {
  if (skeleton_.numKeypoints() > 64)
    throw std::invalid_argument("PersonTriangulator: more than 64 keypoints (anchor bit masks)");
}

void PersonTriangulator::collect(const std::vector<const OpenPosePerson*>& people, int k,
                                 bool with_depth) {
  views_.clear();
  const auto kk = static_cast<std::size_t>(k);
  const KeypointNoiseModel& noise = lifter_.config().keypoint_noise;
  for (std::size_t c = 0; c < people.size(); ++c) {
    const OpenPosePerson* p = people[c];
    if (p == nullptr || !p->has2d() || !p->valid2d[kk] || p->confidence[kk] < noise.min_confidence)
      continue;
    ViewObservation v;
    v.camera = static_cast<int>(c);
    v.pixel_px = p->pixel[kk];
    v.confidence = p->confidence[kk];
    v.sigma_px = noise.sigma(v.confidence);
    if (with_depth && !lifted_[c].empty() && lifted_[c][kk].valid) {
      const LiftedKeypoint& l = lifted_[c][kk];
      v.has_depth = true;
      v.depth_m = l.centre_depth_m;
      v.sigma_depth_m = l.sigma_depth_m;
      v.p_lifted_world = l.p_world;
      v.cov_lifted_world = l.cov_world;
    }
    views_.push_back(v);
  }
}

void PersonTriangulator::solve(const std::vector<const OpenPosePerson*>& people, bool with_depth,
                               HumanObservation& out) {
  out.reset(skeleton_.model(), skeleton_.numKeypoints());
  lift_camera_.assign(static_cast<std::size_t>(skeleton_.numKeypoints()), -1);
  for (int k = 0; k < skeleton_.numKeypoints(); ++k) {
    collect(people, k, with_depth);
    if (views_.empty()) continue;
    const TriangulatedPoint t =
        triangulateKeypoint(cameras_, views_, triangulation_, scratch_2d_, scratch_depth_);
    if (!t.valid) continue;
    out.set(k, t.p_world, t.cov_world, t.confidence, t.source, t.views_2d);
    lift_camera_[static_cast<std::size_t>(k)] = t.camera;
  }
}

// A one-camera keypoint's depth may belong to whatever lies in front of the joint; its
// neighbours at known distances say whether it does (ray_length_constraint.hpp). Anchors are
// multi-view keypoints and keypoints the check has already placed (a heel by its ankle once
// the knee has placed the ankle); passes repeat while they find new anchors.
void PersonTriangulator::constrainOneCameraKeypoints(HumanObservation& out) {
  counts_ = RayConstraintCounts{};
  if (known_lengths_.empty()) return;
  for (int pass = 0; pass < kConstraintPasses; ++pass) {
    const int placed_before = counts_.checked;
    constrainPass(out);
    if (counts_.checked == placed_before) break;
  }
}

void PersonTriangulator::constrainPass(HumanObservation& out) {
  for (int k = 0; k < out.numKeypoints(); ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const int c = lift_camera_[kk];
    if (!out.valid[kk] || out.source[kk] != KeypointSource::kLifted || c < 0) continue;
    anchors_.clear();
    std::uint64_t anchor_bits = 0;
    for (const KnownLength& known : known_lengths_) {
      const int other = known.a == k ? known.b : (known.b == k ? known.a : -1);
      if (other < 0) continue;
      const auto o = static_cast<std::size_t>(other);
      const KeypointSource s = out.source[o];
      if (!out.valid[o] || (s != KeypointSource::kFused && s != KeypointSource::kTriangulated &&
                            s != KeypointSource::kConstrained))
        continue;
      // The residual's spread: the length's and the neighbour's position along the bone
      // (isotropic bound: the mean variance per axis).
      const double sigma = std::sqrt(known.sigma_m * known.sigma_m + out.cov[o].trace() / 3.0);
      anchors_.push_back({out.p_world[o], known.length_m, sigma});
      anchor_bits |= std::uint64_t{1} << o;
    }
    if (anchors_.empty()) continue;
    ++counts_.checked;
    const LiftedKeypoint& lifted = lifted_[static_cast<std::size_t>(c)][kk];
    const Vec3 origin = cameras_[static_cast<std::size_t>(c)].T_world_camera.translation();
    const Vec3 ray = out.p_world[kk] - origin;
    const double t_measured = ray.norm();
    const Vec3 dir = ray / t_measured;
    // Camera z → distance along the ray; the joint lies at or behind the sampled surface.
    const double along = t_measured / lifted.centre_depth_m;
    const RayDepth measured{t_measured, lifted.sigma_depth_m * along};
    const double t_min =
        (lifted.surface_depth_m - ray_config_.gate_k * lifted.sigma_depth_m) * along;
    RayDepth placed;
    const RayConstraintResult result =
        constrainOnRay(origin, dir, measured, t_min, anchors_, ray_config_, &placed);
    switch (result) {
      case RayConstraintResult::kNoAnchor:
        break;
      case RayConstraintResult::kConsistent:
      case RayConstraintResult::kMoved: {
        // Either way the bones helped place it: its lengths are no longer measurements.
        ++(result == RayConstraintResult::kMoved ? counts_.moved : counts_.consistent);
        // The lateral covariance scales with the distance; along the ray, the constraint's.
        const Mat3 P = Mat3::Identity() - dir * dir.transpose();
        const double scale = placed.t / t_measured;
        const Mat3 cov = scale * scale * P * out.cov[kk] * P.transpose() +
                         placed.sigma * placed.sigma * dir * dir.transpose();
        out.set(k, origin + placed.t * dir, cov, out.confidence[kk], KeypointSource::kConstrained,
                0);
        out.anchors[kk] = anchor_bits;
        break;
      }
      case RayConstraintResult::kRejected:
        ++counts_.rejected;
        out.clear(k);
        break;
    }
  }
}

void PersonTriangulator::triangulate(const std::vector<const OpenPosePerson*>& people,
                                     const std::vector<cv::Mat>& depth, HumanObservation& out) {
  if (people.size() != cameras_.size() || (!depth.empty() && depth.size() != cameras_.size())) {
    throw std::invalid_argument("PersonTriangulator: " + std::to_string(people.size()) +
                                " detections and " + std::to_string(depth.size()) +
                                " depth images for " + std::to_string(cameras_.size()) +
                                " cameras");
  }
  for (const OpenPosePerson* p : people) {
    if (p != nullptr && p->has2d() &&
        static_cast<int>(p->pixel.size()) != skeleton_.numKeypoints()) {
      throw std::invalid_argument("PersonTriangulator: a detection has " +
                                  std::to_string(p->pixel.size()) + " keypoints, the skeleton " +
                                  std::to_string(skeleton_.numKeypoints()));
    }
  }
  // 1. The 2D-only skeleton (keypoints seen by two or more cameras).
  for (auto& l : lifted_) l.clear();
  solve(people, false, reference_);
  // 2. Each depth camera's detection lifted against it.
  bool any_depth = false;
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    if (people[c] == nullptr || !people[c]->has2d() || !cameras_[c].has_depth || depth.empty() ||
        depth[c].empty())
      continue;
    lifter_.lift(cameras_[c], depth[c], *people[c],
                 reference_.numValid() > 0 ? &reference_ : nullptr, lifted_[c]);
    any_depth = true;
  }
  // 3. Every keypoint from all its evidence.
  if (any_depth) {
    solve(people, true, out);
    constrainOneCameraKeypoints(out);
  } else {
    counts_ = RayConstraintCounts{};
    out = reference_;
  }
}

}  // namespace sepmon::perception
