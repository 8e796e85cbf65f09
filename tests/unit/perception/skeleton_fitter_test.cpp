// Skeleton fitter: tracks a walking person from points on the visible surfaces of its true
// capsules (two depth cameras, stereo noise), initialised once from noisy keypoints.
#include "sepmon/perception/skeleton_fitter.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "surface_points_support.hpp"

namespace sepmon::perception {
namespace {

using geometry::PoseModel;
using geometry::Skeleton;

const Skeleton& body25() { return Skeleton::get(PoseModel::kBody25); }

using testing::visibleSurfacePoints;

TEST(SkeletonFitterTest, TracksAWalkingPersonFromSurfacePointsWithin5cm) {
  // Two cameras on opposite diagonals of the cell, as a fused cloud for fitting needs: each
  // side of the body is seen by one (with two cameras on one side the far arm is never seen).
  std::vector<Camera> rig = testing::twoCameraRig();
  rig[1] = testing::lookAtCamera("cam1", Vec3(-1.6, 2.3, 1.7), Vec3(0.0, 0.2, 1.0));
  SkeletonFitter fitter(body25());
  std::mt19937 rng(31);
  std::normal_distribution<double> g(0.0, 1.0);
  // First frame: keypoints as 2D lifting would give them, 3 cm per axis off.
  const std::vector<Vec3> truth0 = testing::walkingBody25(0.0);
  HumanObservation init;
  init.reset(PoseModel::kBody25, 25);
  for (int k = 0; k < 25; ++k)
    init.set(k, truth0[static_cast<std::size_t>(k)] + 0.03 * Vec3(g(rng), g(rng), g(rng)),
             Mat3::Identity() * 9e-4, 0.8, KeypointSource::kLifted, 1);
  const int frames = 45;  // 1.5 s at 30 fps: most of a stride cycle
  double mpjpe_sum = 0.0, worst_frame = 0.0, time_ms = 0.0;
  int n_frames = 0;
  for (int f = 0; f < frames; ++f) {
    const std::vector<Vec3> truth = testing::walkingBody25(f / 30.0);
    const std::vector<Vec3> points = visibleSurfacePoints(rig, truth, 3, rng);
    const auto t0 = std::chrono::steady_clock::now();
    const HumanObservation& fit = fitter.fit(points, f == 0 ? &init : nullptr);
    time_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    double err = 0.0;
    int n = 0;
    for (std::size_t k = 0; k < 25; ++k) {
      if (!fit.valid[k]) continue;
      EXPECT_EQ(fit.source[k], KeypointSource::kFitted);
      EXPECT_TRUE(fit.cov[k].allFinite());
      EXPECT_GT(fit.cov[k].determinant(), 0.0);
      err += (fit.p_world[k] - truth[k]).norm();
      ++n;
    }
    // Every keypoint on a bone is estimated (eyes and small toes are on none).
    EXPECT_EQ(n, 21) << "frame " << f;
    const double mpjpe = err / n;
    if (f == 0) continue;  // the criterion: after the first frame
    mpjpe_sum += mpjpe;
    worst_frame = std::max(worst_frame, mpjpe);
    ++n_frames;
  }
  const double mpjpe = mpjpe_sum / n_frames;
  std::printf(
      "skeleton fitter: MPJPE %.1f mm (worst frame %.1f mm), %.1f ms per frame, RMS %.1f mm, %d "
      "inliers\n",
      1e3 * mpjpe, 1e3 * worst_frame, time_ms / frames, 1e3 * fitter.lastRmsResidual(),
      fitter.lastInliers());
  EXPECT_LE(mpjpe, 0.05);
  EXPECT_LE(worst_frame, 0.08);
  // The surface fit is near the stereo noise (≈ 1.5–2.5 cm at 2–3 m), not at a wrong pose.
  EXPECT_LT(fitter.lastRmsResidual(), 0.03);
}

TEST(SkeletonFitterTest, NeedsAnInitialisationAndTheRightModel) {
  SkeletonFitter fitter(body25());
  EXPECT_FALSE(fitter.initialised());
  EXPECT_THROW(fitter.fit({Vec3(0, 0, 1)}), std::invalid_argument);
  HumanObservation coco;
  coco.reset(PoseModel::kCoco18, 18);
  EXPECT_THROW(fitter.fit({Vec3(0, 0, 1)}, &coco), std::invalid_argument);
  HumanObservation empty;
  empty.reset(PoseModel::kBody25, 25);
  EXPECT_THROW(fitter.fit({Vec3(0, 0, 1)}, &empty), std::invalid_argument);
  SkeletonFitterConfig bad;
  bad.point_sigma_m = 0.0;
  EXPECT_THROW(SkeletonFitter(body25(), bad), std::invalid_argument);
  SkeletonFitterConfig bad_floor;
  bad_floor.floor_sigma_m = 0.0;
  EXPECT_THROW(SkeletonFitter(body25(), bad_floor), std::invalid_argument);
  EXPECT_THROW(fitter.reseat(empty), std::logic_error);
}

TEST(SkeletonFitterTest, KeepsKeypointsAboveTheFloorAndReseatsKeepingBoneLengths) {
  // A floor 8 cm up, above the true heels and toes (z ≈ 0.01–0.03 m): it lifts the lowest
  // keypoint against the pull of the foot points (a soft constraint, floor_sigma_m = 1 cm).
  std::vector<Camera> rig = testing::twoCameraRig();
  rig[1] = testing::lookAtCamera("cam1", Vec3(-1.6, 2.3, 1.7), Vec3(0.0, 0.2, 1.0));
  std::mt19937 rng(5);
  const std::vector<Vec3> truth = testing::walkingBody25(0.0);
  HumanObservation init;
  init.reset(PoseModel::kBody25, 25);
  for (int k = 0; k < 25; ++k)
    init.set(k, truth[static_cast<std::size_t>(k)], Mat3::Identity() * 1e-4, 0.8,
             KeypointSource::kLifted, 1);
  const std::vector<Vec3> points = visibleSurfacePoints(rig, truth, 3, rng);
  auto lowest = [](const HumanObservation& h) {
    double z = 1e9;
    for (std::size_t k = 0; k < h.p_world.size(); ++k)
      if (h.valid[k]) z = std::min(z, h.p_world[k].z());
    return z;
  };
  SkeletonFitter free_fitter(body25());
  const double free_z = lowest(free_fitter.fit(points, &init));
  SkeletonFitterConfig config;
  config.floor_z_m = 0.08;
  SkeletonFitter fitter(body25(), config);
  const HumanObservation fit = fitter.fit(points, &init);
  EXPECT_LT(free_z, 0.04);
  EXPECT_GT(lowest(fit), free_z + 0.01);
  // Reseat to the pose shifted by 0.3 m, beyond the points' association reach (0.10 m): the
  // next fit starts there and stays (nothing pulls it back), with the fitter's bone lengths.
  const std::vector<double> lengths = fitter.boneLengths();
  HumanObservation shifted = fit;
  for (std::size_t k = 0; k < 25; ++k)
    if (shifted.valid[k]) shifted.p_world[k] += Vec3(0.3, 0.0, 0.0);
  fitter.reseat(shifted);
  EXPECT_EQ(fitter.boneLengths(), lengths);
  const HumanObservation& again = fitter.fit(points);
  const std::size_t mid = 8;
  EXPECT_GT(again.p_world[mid].x(), fit.p_world[mid].x() + 0.2);
}

}  // namespace
}  // namespace sepmon::perception
