// Keypoint lifting: ray–capsule intersection, the robust depth window, and lifted joint
// centres on a ray-cast capsule body (the body model the lifter assumes) against ground truth.
#include "sepmon/perception/keypoint_lifting.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "keypoint_test_support.hpp"
#include "sepmon/geometry/capsule_distance.hpp"

namespace sepmon::perception {
namespace {

using geometry::PoseModel;
using geometry::Skeleton;

const Skeleton& body25() { return Skeleton::get(PoseModel::kBody25); }

TEST(IntersectRayCapsuleTest, EndsLieOnTheSurfaceAndMissesAreFar) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const geometry::Capsule c{Vec3(u(rng), u(rng), u(rng)) * 0.3,
                              Vec3(u(rng), u(rng), u(rng)) * 0.3, 0.05 + 0.1 * std::abs(u(rng))};
    const Vec3 o(u(rng) * 2.0, u(rng) * 2.0, 2.0 + u(rng));
    const Vec3 target = 0.5 * (c.a + c.b) + 0.3 * Vec3(u(rng), u(rng), u(rng));
    const Vec3 dir = (target - o).normalized();
    auto dist = [&](double t) {
      const Vec3 p = o + t * dir;
      return (p - geometry::closestPointOnSegment(p, c.a, c.b)).norm() - c.radius;
    };
    double t0, t1;
    if (intersectRayCapsule(o, dir, c, &t0, &t1)) {
      ++hits;
      EXPECT_NEAR(dist(t0), 0.0, 1e-9);
      EXPECT_NEAR(dist(t1), 0.0, 1e-9);
      EXPECT_LE(t0, t1);
      EXPECT_LT(dist(0.5 * (t0 + t1)), 1e-12);  // convex: the middle is inside
      EXPECT_GT(dist(t0 - 1e-4), 0.0);
      EXPECT_GT(dist(t1 + 1e-4), 0.0);
    } else {
      // Brute force along the line: never inside.
      for (double t = -1.0; t < 5.0; t += 0.001) ASSERT_GT(dist(t), -1e-9) << i;
    }
  }
  EXPECT_GT(hits, 500);
}

TEST(RobustSurfaceDepthTest, TakesTheNearSurfaceAtAnEdgeAndIgnoresHolesAndFlyingPixels) {
  DepthNoiseModel noise;
  LiftingConfig config;  // 5×5 window, nearest cluster holding >= 20 %
  std::vector<double> scratch;
  cv::Mat depth(20, 20, CV_16UC1, cv::Scalar(4000));  // background at 4 m (1 mm units)
  depth.colRange(0, 10).setTo(2000);                  // the body at 2 m on the left
  depth.at<std::uint16_t>(9, 9) = 0;                  // holes
  depth.at<std::uint16_t>(10, 8) = 0;
  depth.at<std::uint16_t>(10, 11) = 1000;  // one flying pixel in front (1/25 < 20 %)
  SurfaceDepth s;
  // The keypoint at the edge: 2 of the 5 window columns are body.
  ASSERT_TRUE(
      robustSurfaceDepth(depth, 0.001, noise, 424.0, Vec2(10.4, 10.0), config, 0.0, scratch, &s));
  EXPECT_DOUBLE_EQ(s.depth_m, 2.0);
  EXPECT_EQ(s.samples, 8);
  EXPECT_DOUBLE_EQ(s.spread_m, 0.0);
  EXPECT_NEAR(s.slope_m_per_px, 0.0, 1e-12);  // a flat surface
  // Expecting the background picks it instead.
  ASSERT_TRUE(
      robustSurfaceDepth(depth, 0.001, noise, 424.0, Vec2(10.4, 10.0), config, 3.95, scratch, &s));
  EXPECT_DOUBLE_EQ(s.depth_m, 4.0);
  // Expecting a surface that is not there gives nothing.
  EXPECT_FALSE(
      robustSurfaceDepth(depth, 0.001, noise, 424.0, Vec2(10.4, 10.0), config, 3.0, scratch, &s));
  // Inside the background, the flying pixel alone is no surface.
  ASSERT_TRUE(
      robustSurfaceDepth(depth, 0.001, noise, 424.0, Vec2(13.0, 10.0), config, 0.0, scratch, &s));
  EXPECT_DOUBLE_EQ(s.depth_m, 4.0);
  // A window of holes: no depth.
  depth.setTo(0);
  EXPECT_FALSE(
      robustSurfaceDepth(depth, 0.001, noise, 424.0, Vec2(5, 5), config, 0.0, scratch, &s));
  // Metres as float work the same (a 3×3 corner window); other types are rejected.
  cv::Mat metres(20, 20, CV_32FC1, cv::Scalar(2.5f));
  ASSERT_TRUE(
      robustSurfaceDepth(metres, 0.001, noise, 424.0, Vec2(0, 0), config, 0.0, scratch, &s));
  EXPECT_EQ(s.samples, 9);
  EXPECT_DOUBLE_EQ(s.depth_m, 2.5);
  cv::Mat bad(20, 20, CV_8UC1, cv::Scalar(1));
  EXPECT_THROW(robustSurfaceDepth(bad, 0.001, noise, 424.0, Vec2(5, 5), config, 0.0, scratch, &s),
               std::invalid_argument);
}

TEST(RobustSurfaceDepthTest, MeasuresTheSlopeOfATiltedSurface) {
  // z = 2 m + 1 mm per column: slope 1 mm/px, median at the centre column.
  cv::Mat depth(20, 20, CV_32FC1);
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 20; ++c) depth.at<float>(r, c) = static_cast<float>(2.0 + 0.001 * c);
  std::vector<double> scratch;
  SurfaceDepth s;
  ASSERT_TRUE(robustSurfaceDepth(depth, 0.001, DepthNoiseModel{}, 424.0, Vec2(10, 10),
                                 LiftingConfig{}, 0.0, scratch, &s));
  EXPECT_NEAR(s.depth_m, 2.010, 1e-6);
  EXPECT_NEAR(s.slope_m_per_px, 0.001, 1e-6);
}

TEST(SurfaceDepthVarianceTest, IndependentPixelNoiseGivesTheMediansSpread) {
  // A flat surface at 2.5 m with independent pixel noise sigma_z = 20 mm (a 5×5 window, the
  // expected depth known): the only error is the window median's. Its normalised errors'
  // 95th percentile must be 1.96 within 10 %: at 4000 windows the quantile's standard error is
  // sqrt(0.95·0.05/4000)/φ(1.96) = 0.059 (3 % of 1.96), so 10 % is over 3 standard errors.
  // Counting every spread above the sensor noise as structure (the MAD's own sampling scatter
  // puts half of the windows there) makes it about 1.5: too wide.
  DepthNoiseModel noise;
  noise.baseline = 0.05;
  noise.subpixel = 0.020 * 424.0 * 0.05 / (2.5 * 2.5);  // sigma_z(2.5 m) = 20 mm
  LiftingConfig config;
  config.correlated_depth_noise = false;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> scratch, z;
  cv::Mat depth(5, 5, CV_32FC1);
  int structure = 0;
  const int draws = 4000;
  for (int i = 0; i < draws; ++i) {
    for (int r = 0; r < 5; ++r)
      for (int c = 0; c < 5; ++c) depth.at<float>(r, c) = static_cast<float>(2.5 + 0.020 * g(rng));
    SurfaceDepth s;
    ASSERT_TRUE(
        robustSurfaceDepth(depth, 0.001, noise, 424.0, Vec2(2, 2), config, 2.5, scratch, &s));
    const double sigma_pixel = noise.sigmaZ(s.depth_m, 424.0);
    const double var = surfaceDepthVariance(s, sigma_pixel, false);
    const double median_var = std::pow(1.2533141373155 * sigma_pixel, 2) / s.samples;
    structure += var > 2.0 * median_var ? 1 : 0;
    z.push_back(std::abs(s.depth_m - 2.5) / std::sqrt(var));
  }
  std::sort(z.begin(), z.end());
  const double q95 = z[static_cast<std::size_t>(0.95 * draws)];
  std::printf("flat window: q95 |e|/sigma %.3f, spread taken as structure in %.3f\n", q95,
              static_cast<double>(structure) / draws);
  EXPECT_NEAR(q95, 1.96, 0.196);
  // The one-sided 95 % test flags about 5 % of pure-noise windows (the asymptotic MAD
  // variance at n = 25: between 2 % and 10 %).
  EXPECT_GT(structure, 0.02 * draws);
  EXPECT_LT(structure, 0.10 * draws);
  // Structure: the window's depths spread evenly over ±55 mm in no plane (a rim, folds of
  // clothing), far beyond the noise's bound. It counts in full.
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c)
      depth.at<float>(r, c) =
          static_cast<float>(2.5 + 0.055 * (((r * 5 + c) * 7) % 25 - 12) / 12.0);
  SurfaceDepth s;
  ASSERT_TRUE(robustSurfaceDepth(depth, 0.001, noise, 424.0, Vec2(2, 2), config, 2.5, scratch, &s));
  const double sigma_pixel = noise.sigmaZ(s.depth_m, 424.0);
  EXPECT_GT(s.spread_m, 1.39 * sigma_pixel);  // the bound at n = 25: sqrt(1 + 0.767)
  EXPECT_GE(surfaceDepthVariance(s, sigma_pixel, false),
            s.spread_m * s.spread_m - sigma_pixel * sigma_pixel);
}

// A person of the walking sequence seen by cam0, its exact 2D keypoints as an OpenPose person.
struct Scene {
  Camera cam = testing::twoCameraRig()[0];
  std::vector<Vec3> truth;
  OpenPosePerson person;
  HumanObservation reference;
};

Scene makeScene(double t, std::mt19937& rng, double sigma_px) {
  // Pixel noise sigma_px (0: exact projections).
  Scene s;
  s.truth = testing::walkingBody25(t);
  std::normal_distribution<double> g(0.0, 1.0);
  s.reference.reset(PoseModel::kBody25, 25);
  for (std::size_t k = 0; k < 25; ++k) {
    Vec2 px;
    const bool ok = projectWorldPoint(s.cam, s.truth[k], &px);
    if (ok && sigma_px > 0.0) px += sigma_px * Vec2(g(rng), g(rng));
    s.person.pixel.push_back(ok ? px : Vec2::Zero());
    s.person.confidence.push_back(ok ? 1.0 : 0.0);
    s.person.valid2d.push_back(ok);
    // The reference is the truth: no uncertainty to propagate into the offsets.
    s.reference.set(static_cast<int>(k), s.truth[k], Mat3::Zero(), 1.0,
                    KeypointSource::kTriangulated, 2);
  }
  return s;
}

TEST(KeypointLifterTest, CorrectsFromTheSurfaceToTheJointCentre) {
  // Noise-free depth and exact pixels: the remaining error is the window median on a curved
  // surface and rounding the pixel (0.5 px ≈ 3 mm laterally at 2.5 m moves the surface
  // depth by < 0.1 mm on a 5 cm capsule), so < 5 mm for unoccluded keypoints.
  std::mt19937 rng(1);
  const Scene s = makeScene(0.3, rng, 0.0);
  const cv::Mat depth = testing::renderDepth(s.cam, body25(), s.truth);
  KeypointLifter lifter(body25());
  std::vector<LiftedKeypoint> with_ref, self, surface;
  lifter.lift(s.cam, depth, s.person, &s.reference, with_ref);
  lifter.lift(s.cam, depth, s.person, nullptr, self);
  double err_ref = 0.0, err_self = 0.0, err_surface = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < 25; ++k) {
    if (!with_ref[k].valid || with_ref[k].occluded) continue;
    ++n;
    const Vec2 xn = pixelToNormalized(s.cam.intrinsics, s.person.pixel[k]);
    const Vec3 p_surface =
        s.cam.T_world_camera * (with_ref[k].surface_depth_m * Vec3(xn.x(), xn.y(), 1.0));
    EXPECT_LT((with_ref[k].p_world - s.truth[k]).norm(), 0.005)
        << body25().keypointNames()[k] << " offset " << with_ref[k].offset_m;
    err_ref += (with_ref[k].p_world - s.truth[k]).norm() / 1.0;
    err_self += (self[k].p_world - s.truth[k]).norm();
    err_surface += (p_surface - s.truth[k]).norm();
  }
  ASSERT_GE(n, 12);
  std::printf(
      "lifting: mean error with reference %.1f mm, self-consistent %.1f mm, surface %.1f mm (%d "
      "keypoints)\n",
      1e3 * err_ref / n, 1e3 * err_self / n, 1e3 * err_surface / n, n);
  // Without the correction the error is the radius (5.5–15 cm); the self-consistent offsets
  // (from the lifted neighbours) must recover most of it.
  EXPECT_GT(err_surface / n, 0.05);
  EXPECT_LT(err_self / n, 0.015);
}

TEST(KeypointLifterTest, AJointsOwnEndCapSetsItsOffsetWhenANeighbourIsMissing) {
  // The shoulder is the end of the flank (radius 0.15 m) and of the collarbone (0.08 m). With
  // the hip missing from the reference, the flank's capsule cannot be built, but its end cap
  // around the shoulder is still body: the offset stays 0.15 m along a ray through the
  // centre, not the collarbone's 0.08 m (which put the shoulder 7 cm too near the camera).
  // Noise-free depth and exact pixels: the lifted shoulder is within 5 mm (the window median
  // on the curved cap, as in CorrectsFromTheSurfaceToTheJointCentre).
  std::mt19937 rng(1);
  Scene s = makeScene(0.3, rng, 0.0);
  const cv::Mat depth = testing::renderDepth(s.cam, body25(), s.truth);
  const int shoulder = body25().keypointIndex("RShoulder");
  const int hip = body25().keypointIndex("RHip");
  s.reference.clear(hip);
  KeypointLifter lifter(body25());
  std::vector<LiftedKeypoint> out;
  lifter.lift(s.cam, depth, s.person, &s.reference, out);
  const LiftedKeypoint& l = out[static_cast<std::size_t>(shoulder)];
  ASSERT_TRUE(l.valid);
  ASSERT_FALSE(l.occluded);
  EXPECT_NEAR(l.offset_m, 0.15, 0.005);
  EXPECT_LT((l.p_world - s.truth[static_cast<std::size_t>(shoulder)]).norm(), 0.005);
}

TEST(KeypointLifterTest, CovarianceMatchesErrorsFromIndependentPixelAndDepthNoise) {
  // Pixel noise 2 px, depth noise sigma_z(z) independent per pixel (so the window median's
  // error is 1.25 sigma_z/sqrt(n): correlated_depth_noise = false), offsets from the true
  // skeleton with no residual: what remains is the sensor model of the covariance, with the
  // window's spread and slope terms for limbs near edges and tilted surfaces.
  // 60 frames × ~13 keypoints ≈ 780 samples: coverage SE ≈ 0.8 %, so [0.90, 0.99] is > 6 SE.
  LiftingConfig config;
  config.correlated_depth_noise = false;
  config.offset_residual_fraction = 0.0;
  config.keypoint_noise.sigma_px = 2.0;
  KeypointLifter lifter(body25(), config);
  std::mt19937 rng(21);
  std::vector<LiftedKeypoint> out;
  int n = 0, inside = 0;
  double nse_sum = 0.0;
  for (int f = 0; f < 60; ++f) {
    const Scene s = makeScene(0.05 * f, rng, 2.0);
    const cv::Mat depth = testing::renderDepth(s.cam, body25(), s.truth, &rng);
    lifter.lift(s.cam, depth, s.person, &s.reference, out);
    for (std::size_t k = 0; k < 25; ++k) {
      if (!out[k].valid || out[k].occluded) continue;
      const Vec3 e = out[k].p_world - s.truth[k];
      const double nse = e.dot(out[k].cov_world.ldlt().solve(e));
      ++n;
      nse_sum += nse;
      inside += nse <= 7.814727903251178 ? 1 : 0;
    }
  }
  const double coverage = static_cast<double>(inside) / n;
  std::printf("lifting coverage %.3f, mean NSE %.2f over %d keypoints\n", coverage, nse_sum / n, n);
  EXPECT_GE(coverage, 0.90);
  EXPECT_LE(coverage, 0.99);
}

TEST(KeypointLifterTest, TwoDOnlyCamerasAndMissingDepthGiveNoPoint) {
  std::mt19937 rng(1);
  Scene s = makeScene(0.0, rng, 0.0);
  KeypointLifter lifter(body25());
  std::vector<LiftedKeypoint> out;
  const cv::Mat empty;
  lifter.lift(s.cam, empty, s.person, nullptr, out);
  for (const LiftedKeypoint& k : out) {
    EXPECT_FALSE(k.valid);
    EXPECT_EQ(k.has_2d, true);
  }
  s.cam.has_depth = false;
  const cv::Mat depth = testing::renderDepth(s.cam, body25(), s.truth);
  lifter.lift(s.cam, depth, s.person, nullptr, out);
  for (const LiftedKeypoint& k : out) EXPECT_FALSE(k.valid);
  OpenPosePerson coco;
  coco.pixel.resize(18);
  coco.confidence.resize(18);
  coco.valid2d.resize(18);
  EXPECT_THROW(lifter.lift(s.cam, depth, coco, nullptr, out), std::invalid_argument);
}

}  // namespace
}  // namespace sepmon::perception
