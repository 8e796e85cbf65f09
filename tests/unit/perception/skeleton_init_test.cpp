// Cloud-only initialisation of the skeleton fitter: a walking person seen by two depth cameras
// at several headings and places, initialised from its surface points alone, and then tracked.
#include "sepmon/perception/skeleton_init.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "surface_points_support.hpp"

namespace sepmon::perception {
namespace {

using geometry::PoseModel;
using geometry::Skeleton;
using testing::visibleSurfacePoints;

const Skeleton& body25() { return Skeleton::get(PoseModel::kBody25); }

// Cameras on opposite diagonals of the cell (as the fitter test): each side of the body is
// seen by one.
std::vector<Camera> diagonalRig() {
  std::vector<Camera> rig = testing::twoCameraRig();
  rig[1] = testing::lookAtCamera("cam1", Vec3(-1.6, 2.3, 1.7), Vec3(0.0, 0.2, 1.0));
  return rig;
}

// The walking person at time t, turned by `yaw` about its MidHip and moved to `xy`.
std::vector<Vec3> placedWalker(double t, double yaw, const Vec2& xy) {
  std::vector<Vec3> p = testing::walkingBody25(t, Vec3::Zero(), 0.0);
  const Mat3 R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 pivot(p[8].x(), p[8].y(), 0.0);
  for (Vec3& k : p) k = R * (k - pivot) + Vec3(xy.x(), xy.y(), 0.0);
  return p;
}

// Mean error over the fitted keypoints (those in `only`, when given).
double mpjpe(const HumanObservation& fit, const std::vector<Vec3>& truth, int* n_out,
             const std::vector<bool>* only = nullptr) {
  double err = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (!fit.valid[k] || (only != nullptr && !(*only)[k])) continue;
    err += (fit.p_world[k] - truth[k]).norm();
    ++n;
  }
  *n_out = n;
  return n > 0 ? err / n : 1e9;
}

struct Case {
  double yaw_deg;
  Vec2 xy;
  double t;  // s into the stride: legs apart (0) or together (≈ 0.28)
};
const Case kCases[] = {{0.0, {-0.4, 0.2}, 0.0},   {90.0, {0.3, 0.0}, 0.1},
                       {180.0, {0.0, 0.5}, 0.28}, {-120.0, {-0.3, -0.2}, 0.4},
                       {45.0, {0.4, 0.4}, 0.2},   {-30.0, {0.0, 0.0}, 0.55}};

TEST(SkeletonInitTest, StandingPoseHasTheStatureAndFacesItsYaw) {
  HumanObservation pose;
  standingPose(body25(), 1.80, Vec3(1.0, 2.0, 0.0), M_PI / 2, 0.0, pose);
  const int nose = body25().keypointIndex("Nose"), neck = body25().keypointIndex("Neck");
  const int ls = body25().keypointIndex("LShoulder"), rs = body25().keypointIndex("RShoulder");
  const int mid = body25().keypointIndex("MidHip");
  // Winter's proportions: shoulders at 0.818 H, hips at 0.530 H (hand-computed for H = 1.8).
  EXPECT_NEAR(pose.p_world[static_cast<std::size_t>(neck)].z(), 0.818 * 1.8, 1e-12);
  EXPECT_NEAR(pose.p_world[static_cast<std::size_t>(mid)].z(), 0.530 * 1.8, 1e-12);
  EXPECT_NEAR(pose.p_world[static_cast<std::size_t>(mid)].x(), 1.0, 1e-12);
  // Facing +y: the nose is ahead in +y, the left shoulder towards -x.
  EXPECT_GT(pose.p_world[static_cast<std::size_t>(nose)].y(), 2.05);
  EXPECT_LT(pose.p_world[static_cast<std::size_t>(ls)].x(), 0.9);
  EXPECT_GT(pose.p_world[static_cast<std::size_t>(rs)].x(), 1.1);
  EXPECT_THROW(standingPose(body25(), 0.0, Vec3::Zero(), 0.0, 0.0, pose), std::invalid_argument);
}

TEST(SkeletonInitTest, InitialisesAPersonAtAnyHeadingFromItsSurfacePoints) {
  const std::vector<Camera> rig = diagonalRig();
  SkeletonInitialiser init(body25());
  std::mt19937 rng(7);
  double worst = 0.0, sum = 0.0, time_ms = 0.0;
  for (const Case& c : kCases) {
    const std::vector<Vec3> truth = placedWalker(c.t, c.yaw_deg * M_PI / 180.0, c.xy);
    const std::vector<Vec3> points = visibleSurfacePoints(rig, truth, 3, rng);
    SkeletonInitResult r;
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(init.initialise(points, r)) << r.description;
    time_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    int n = 0;
    const double e = mpjpe(r.keypoints, truth, &n);
    std::printf("yaw %6.1f deg at (%.1f, %.1f): init MPJPE %.1f mm; %s\n", c.yaw_deg, c.xy.x(),
                c.xy.y(), 1e3 * e, r.description.c_str());
    EXPECT_EQ(n, 21);  // every keypoint on a bone
    // The height from the top of the head capsule (ears 1.64 m + radius 0.11 m ≈ 1.75 m).
    EXPECT_NEAR(r.height_m, 1.75, 0.05);
    // The facing is right: a left/right swap puts the shoulders ≈ 0.36 m off.
    const std::size_t ls = 5, rs = 2;
    EXPECT_LT((r.keypoints.p_world[ls] - truth[ls]).norm(), 0.15) << "yaw " << c.yaw_deg;
    EXPECT_LT((r.keypoints.p_world[rs] - truth[rs]).norm(), 0.15) << "yaw " << c.yaw_deg;
    worst = std::max(worst, e);
    sum += e;
  }
  const double n = static_cast<double>(std::size(kCases));
  std::printf("cloud-only init: mean MPJPE %.1f mm, worst %.1f mm, %.1f ms per init\n",
              1e3 * sum / n, 1e3 * worst, time_ms / n);
  // Within the tracking fitter's basin: its point association reaches 0.10 m.
  EXPECT_LT(worst, 0.10);
}

TEST(SkeletonInitTest, TracksAWalkingPersonFromTheCloudAloneWithin5cm) {
  // Issue 6: "tracks a simulated person from the fused cloud alone with MPJPE ≤ 5 cm after
  // the first frame" — here without any keypoint input, the first frame from the init; over
  // the keypoints whose bones the cloud shows (visibleKeypoints: a hidden upper arm inside the
  // flank capsule leaves no points to fit).
  const std::vector<Camera> rig = diagonalRig();
  SkeletonInitialiser init(body25());
  SkeletonFitter fitter(body25());
  std::mt19937 rng(11);
  double sum = 0.0, sum_all = 0.0, worst = 0.0;
  int frames = 0, visible_sum = 0;
  for (int f = 0; f < 30; ++f) {
    const std::vector<Vec3> truth = testing::walkingBody25(f / 30.0);
    const std::vector<Vec3> points = visibleSurfacePoints(rig, truth, 3, rng);
    SkeletonInitResult r;
    if (f == 0) {
      ASSERT_TRUE(init.initialise(points, r)) << r.description;
    }
    const HumanObservation& fit = fitter.fit(points, f == 0 ? &r.keypoints : nullptr);
    const std::vector<bool> visible = testing::visibleKeypoints(body25(), truth, points);
    int n = 0, n_all = 0;
    const double e = mpjpe(fit, truth, &n, &visible);
    const double e_all = mpjpe(fit, truth, &n_all);
    if (f == 0) continue;
    sum += e;
    sum_all += e_all;
    visible_sum += n;
    worst = std::max(worst, e);
    ++frames;
  }
  std::printf(
      "tracking from the cloud-only init: MPJPE %.1f mm over visible keypoints (%.1f of 21 on "
      "average; worst frame %.1f mm), %.1f mm over all\n",
      1e3 * sum / frames, static_cast<double>(visible_sum) / frames, 1e3 * worst,
      1e3 * sum_all / frames);
  EXPECT_LE(sum / frames, 0.05);
  EXPECT_LE(worst, 0.08);
}

TEST(SkeletonInitTest, RefusesPointsThatCannotBeAStandingPerson) {
  SkeletonInitialiser init(body25());
  SkeletonInitResult r;
  EXPECT_FALSE(init.initialise({Vec3(0, 0, 1)}, r));
  EXPECT_NE(r.description.find("too few"), std::string::npos);
  std::vector<Vec3> low;  // a 0.5 m high box of points: a chair, not a person
  for (int i = 0; i < 500; ++i)
    low.emplace_back(0.01 * (i % 20), 0.01 * (i / 20 % 20), 0.5 * (i % 7) / 6.0);
  EXPECT_FALSE(init.initialise(low, r));
  EXPECT_NE(r.description.find("no standing person"), std::string::npos);
  SkeletonInitConfig bad;
  bad.icp_rounds = 0;
  EXPECT_THROW(SkeletonInitialiser(body25(), bad), std::invalid_argument);
}

}  // namespace
}  // namespace sepmon::perception
