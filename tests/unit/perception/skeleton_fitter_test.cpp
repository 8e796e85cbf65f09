// Skeleton fitter: tracks a walking person from points on the visible surfaces of its true
// capsules (two depth cameras, stereo noise), initialised once from noisy keypoints.
#include "sepmon/perception/skeleton_fitter.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "sepmon/perception/skeleton_init.hpp"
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
    if (f == 0) continue;  // the issue's criterion: after the first frame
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

TEST(SkeletonFitterTest, FeetInTheFloorsBandStandOnItWhereTheHipsFace) {
  // The background removal takes the floor's noise band with the feet in it (7-9 cm at 3 m,
  // docs/perception.md): here every point below 0.12 m is gone. Each foot starts wrong,
  // raised 4 cm and turned 60 deg about its ankle (its capsule, 6 cm in radius, stays below the
  // cut). With no points of their own, the feet go where a standing person's are: the heel and toe
  // keypoints on the floor (sole_height_m 1 cm above it, sigma 3 cm), the foot along the hips'
  // forward. Without those priors a hidden foot keeps its start.
  std::vector<Camera> rig = testing::twoCameraRig();
  rig[1] = testing::lookAtCamera("cam1", Vec3(-1.6, 2.3, 1.7), Vec3(0.0, 0.2, 1.0));
  std::mt19937 rng(11);
  const double yaw = 30.0 * M_PI / 180.0;
  HumanObservation stand;
  standingPose(body25(), 1.75, Vec3(0.0, 0.2, 0.0), yaw, 0.0, stand);
  const std::vector<Vec3>& truth = stand.p_world;
  std::vector<Vec3> points;
  for (const Vec3& p : visibleSurfacePoints(rig, truth, 3, rng))
    if (p.z() > 0.12) points.push_back(p);
  const auto& names = body25().keypointNames();
  auto index = [&](const char* name) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  HumanObservation init = stand;
  const Mat3 turn = Eigen::AngleAxisd(M_PI / 3.0, Vec3::UnitZ()).toRotationMatrix();
  for (const char* side : {"R", "L"}) {
    const Vec3 ankle = truth[index((std::string(side) + "Ankle").c_str())];
    for (const char* end : {"Heel", "BigToe"}) {
      const std::size_t k = index((std::string(side) + end).c_str());
      init.p_world[k] = ankle + turn * (truth[k] - ankle) + Vec3(0.0, 0.0, 0.04);
    }
  }
  SkeletonFitterConfig config;
  config.floor_z_m = 0.0;
  SkeletonFitter fitter(body25(), config);
  const HumanObservation* fit = nullptr;
  for (int f = 0; f < 10; ++f) fit = &fitter.fit(points, f == 0 ? &init : nullptr);
  const Vec2 forward(std::cos(yaw), std::sin(yaw));
  for (const char* side : {"R", "L"}) {
    const std::size_t heel = index((std::string(side) + "Heel").c_str());
    const std::size_t toe = index((std::string(side) + "BigToe").c_str());
    // Within 2 cm of the true height (the prior's mean is 1.25 mm from it; the start was
    // 4 cm off), and within 15 deg of the hips' forward (the truth's toe-out is 4 deg).
    EXPECT_NEAR(fit->p_world[heel].z(), truth[heel].z(), 0.02) << side;
    EXPECT_NEAR(fit->p_world[toe].z(), truth[toe].z(), 0.02) << side;
    const Vec2 foot = (fit->p_world[toe] - fit->p_world[heel]).head<2>().normalized();
    EXPECT_GT(foot.dot(forward), std::cos(15.0 * M_PI / 180.0)) << side;
  }
}

}  // namespace
}  // namespace sepmon::perception
