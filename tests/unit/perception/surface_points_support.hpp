#pragma once
// Test support for the skeleton fitter and its initialisation: the points where depth
// cameras' pixel rays first hit a BODY_25 person's capsules, with stereo noise.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "keypoint_test_support.hpp"

namespace sepmon::perception::testing {

// Points where the pixel rays (every `stride`-th pixel) of each camera first hit the body's
// capsules, moved along the ray by the camera's stereo noise sigma_z(z).
inline std::vector<Vec3> visibleSurfacePoints(const std::vector<Camera>& rig,
                                              const std::vector<Vec3>& keypoints, int stride,
                                              std::mt19937& rng) {
  const geometry::Skeleton& body25 = geometry::Skeleton::get(geometry::PoseModel::kBody25);
  const std::vector<bool> valid(keypoints.size(), true);
  const geometry::HumanCapsules body = geometry::buildHumanCapsules(body25, keypoints, valid);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Vec3> points;
  for (const Camera& cam : rig) {
    const cv::Mat depth = renderDepth(cam, body25, keypoints);
    const Vec3 origin = cam.T_world_camera.translation();
    for (int row = 0; row < depth.rows; row += stride) {
      for (int col = 0; col < depth.cols; col += stride) {
        if (depth.at<float>(row, col) <= 0.0f) continue;
        const Vec3 dir = pixelRayWorld(cam, Vec2(col, row));
        double t_hit = std::numeric_limits<double>::infinity();
        for (const geometry::Capsule& c : body.capsules) {
          double t0, t1;
          if (intersectRayCapsule(origin, dir, c, &t0, &t1) && t0 > 0.0)
            t_hit = std::min(t_hit, t0);
        }
        if (!std::isfinite(t_hit)) continue;  // the floor
        const double z = t_hit * dir.dot(cam.T_world_camera.linear().col(2));
        t_hit += cam.noise.sigmaZ(z, cam.intrinsics.fx) * g(rng) * t_hit / z;
        points.push_back(origin + t_hit * dir);
      }
    }
  }
  return points;
}

/// Keypoints whose bones are visible in `points`: at least `min_points` of the points lie
/// nearest (on the union of the true capsules) to a bone segment ending at the keypoint, and
/// within `max_distance_m` of its surface (points farther away are not the body's).
/// Parts hidden inside another capsule (an upper arm inside the flank's) leave no points of
/// their own, and no fit can place them from the cloud: they are left out of the MPJPE.
inline std::vector<bool> visibleKeypoints(const geometry::Skeleton& skeleton,
                                          const std::vector<Vec3>& truth,
                                          const std::vector<Vec3>& points, int min_points = 30,
                                          double max_distance_m = 1e9) {
  const std::vector<bool> valid(truth.size(), true);
  const geometry::HumanCapsules body = geometry::buildHumanCapsules(skeleton, truth, valid);
  std::vector<int> count(truth.size(), 0);
  for (const Vec3& x : points) {
    double best = std::numeric_limits<double>::infinity();
    int best_s = -1;
    for (std::size_t c = 0; c < body.capsules.size(); ++c) {
      const geometry::Capsule& cap = body.capsules[c];
      const Vec3 d = x - cap.a, ab = cap.b - cap.a;
      const double t =
          ab.squaredNorm() > 0 ? std::clamp(d.dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
      const double dist = (d - t * ab).norm() - cap.radius;
      if (dist < best) best = dist, best_s = body.segment[c];
    }
    if (best_s < 0 || std::abs(best) > max_distance_m) continue;
    const geometry::Segment& seg = skeleton.segments()[static_cast<std::size_t>(best_s)];
    if (!seg.isBone()) continue;
    ++count[static_cast<std::size_t>(seg.a)];
    ++count[static_cast<std::size_t>(seg.b)];
  }
  std::vector<bool> visible(truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k) visible[k] = count[k] >= min_points;
  return visible;
}

}  // namespace sepmon::perception::testing
