// Fusion of two simulated depth cameras of an analytic scene (floor plane + sphere), rendered
// here by ray casting: the fused cloud lies on the true surfaces.
#include "sepmon/perception/cloud_fusion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>

#include <tbb/task_arena.h>
#include <opencv2/core.hpp>

#include "sepmon/common/error.hpp"

namespace sepmon::perception {
namespace {

const Vec3 kSphereCentre(0.0, 0.0, 0.5);
constexpr double kSphereRadius = 0.3;

// Camera at `eye` looking at `target` (camera frame: x right, y down, z ahead; world z up).
Camera lookAt(const std::string& name, const Vec3& eye, const Vec3& target) {
  Camera c;
  c.name = name;
  const Vec3 z = (target - eye).normalized();
  const Vec3 x = z.cross(Vec3::UnitZ()).normalized();
  const Vec3 y = z.cross(x);
  c.T_world_camera.linear() << x, y, z;
  c.T_world_camera.translation() = eye;
  return c;
}

double distanceToScene(const Vec3& p) {
  return std::min(std::abs(p.z()), std::abs((p - kSphereCentre).norm() - kSphereRadius));
}

// Depth along the optical axis of the first hit of the pixel's ray with the floor (z = 0) or
// the sphere; 0 when nothing is hit. Optional Gaussian noise of the camera's sigma_z(z).
cv::Mat render(const Camera& cam, std::mt19937* rng) {
  const Intrinsics& k = cam.intrinsics;
  cv::Mat depth(k.height, k.width, CV_16UC1, cv::Scalar(0));
  std::normal_distribution<double> unit(0.0, 1.0);
  const Mat3 R = cam.T_world_camera.linear();
  const Vec3 o = cam.T_world_camera.translation();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Vec3 ray_cam((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);  // unit z
      const Vec3 d = R * ray_cam;
      double t = std::numeric_limits<double>::infinity();
      if (d.z() < 0.0) t = -o.z() / d.z();
      const Vec3 oc = o - kSphereCentre;
      const double a = d.squaredNorm(), b = oc.dot(d),
                   c = oc.squaredNorm() - kSphereRadius * kSphereRadius;
      const double disc = b * b - a * c;
      if (disc >= 0.0) {
        const double ts = (-b - std::sqrt(disc)) / a;
        if (ts > 0.0) t = std::min(t, ts);
      }
      if (!std::isfinite(t)) continue;
      double z = t;  // ray_cam has unit z, so the ray parameter is the depth
      if (rng) z += cam.noise.sigmaZ(z, k.fx) * unit(*rng);
      const double raw = std::round(z / cam.depth_scale);
      if (raw >= 1 && raw <= 65535) depth.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(raw);
    }
  }
  return depth;
}

std::vector<Camera> twoCameras() {
  return {lookAt("left", Vec3(2.2, -0.6, 1.6), Vec3(0, 0, 0.4)),
          lookAt("right", Vec3(-0.5, 2.3, 1.7), Vec3(0, 0, 0.4))};
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(CloudFuserTest, NoiseFreeFusedCloudLiesOnTheSceneSurfaces) {
  const std::vector<Camera> cams = twoCameras();
  CloudFuser fuser(cams);
  FusedCloud fused;
  fuser.fuse({render(cams[0], nullptr), render(cams[1], nullptr)}, fused);
  ASSERT_TRUE(fused.complete());
  ASSERT_GT(fused.cloud.size(), 300000u);
  std::size_t per_camera[2] = {0, 0};
  double worst = 0.0;
  for (std::size_t i = 0; i < fused.cloud.size(); ++i) {
    ASSERT_LT(fused.cloud.camera[i], 2);
    ++per_camera[fused.cloud.camera[i]];
    worst = std::max(worst, distanceToScene(fused.cloud.xyz[i].cast<double>()));
  }
  EXPECT_GT(per_camera[0], 100000u);
  EXPECT_GT(per_camera[1], 100000u);
  // Only the 1 mm depth quantisation (<= 0.5 mm along z, times the ray length <= 1.5) and
  // float rounding remain; grazing floor pixels far away stretch it, so bound by 2 mm.
  EXPECT_LT(worst, 2e-3);
}

TEST(CloudFuserTest, NoisyFusedCloudIsWithinTheConfiguredNoise) {
  const std::vector<Camera> cams = twoCameras();
  CloudFuser fuser(cams);
  std::mt19937 rng(7);
  FusedCloud fused;
  fuser.fuse({render(cams[0], &rng), render(cams[1], &rng)}, fused);
  std::vector<double> error, sigma;
  error.reserve(fused.cloud.size());
  for (std::size_t i = 0; i < fused.cloud.size(); ++i) {
    const Vec3 p = fused.cloud.xyz[i].cast<double>();
    error.push_back(distanceToScene(p));
    const Camera& c = cams[fused.cloud.camera[i]];
    const double z = (c.T_world_camera.inverse() * p).z();
    sigma.push_back(c.noise.sigmaZ(z, c.intrinsics.fx));
  }
  const double median_error = median(error), median_sigma = median(sigma);
  // Depth noise dz moves a point along its ray by dz * |ray| (|ray| <= 1.5); its distance to
  // the surface is |dz| |ray . n| <= 1.5 |dz|, and median |dz| = 0.674 sigma_z: the median
  // error is at most ~1.0 sigma_z (the acceptance bound) ...
  EXPECT_LE(median_error, median_sigma);
  // ... and not far below the noise either (the grazing rays shrink it, not to zero).
  EXPECT_GT(median_error, 0.2 * median_sigma);
}

TEST(CloudFuserTest, CropBoxAndVoxelGridApplyToTheFusedCloud) {
  const std::vector<Camera> cams = twoCameras();
  FilterConfig filter;
  filter.crop_world = Aabb{Vec3(-0.5, -0.5, 0.05), Vec3(0.5, 0.5, 1.0)};  // the sphere only
  filter.voxel_size = 0.02;
  CloudFuser fuser(cams, filter);
  FusedCloud fused;
  fuser.fuse({render(cams[0], nullptr), render(cams[1], nullptr)}, fused);
  ASSERT_GT(fused.cloud.size(), 100u);
  EXPECT_GT(fused.valid_depth_pixels, fused.cropped_points);
  EXPECT_GT(fused.cropped_points, fused.cloud.size());
  for (const Vec3f& p : fused.cloud.xyz) {
    ASSERT_TRUE(filter.crop_world->contains(p));
    // A voxel centroid of sphere points lies within the voxel's half diagonal of the surface.
    ASSERT_LT(std::abs((p.cast<double>() - kSphereCentre).norm() - kSphereRadius),
              0.02 * std::sqrt(3.0) / 2.0);
  }
  // The seen part of the sphere (two views, ~60 % of 4 pi r^2 = 0.68 m^2) in 2 cm voxels
  // holds some 0.68 / 0.0004 = 1700 voxels (a shell of voxels: up to ~2x).
  EXPECT_GT(fused.cloud.size(), 1000u);
  EXPECT_LT(fused.cloud.size(), 5000u);
}

TEST(CloudFuserTest, AMissingDepthImageMakesTheFrameIncomplete) {
  const std::vector<Camera> cams = twoCameras();
  CloudFuser fuser(cams);
  FusedCloud fused;
  fuser.fuse({render(cams[0], nullptr), cv::Mat()}, fused);
  EXPECT_FALSE(fused.complete());
  ASSERT_EQ(fused.status.size(), 2u);
  EXPECT_EQ(fused.status[0], CameraFrameStatus::kOk);
  EXPECT_EQ(fused.status[1], CameraFrameStatus::kMissing);
  EXPECT_GT(fused.cloud.size(), 0u);
  for (std::uint8_t c : fused.cloud.camera) ASSERT_EQ(c, 0);
}

TEST(CloudFuserTest, ABadImageThrowsAndNamesTheCamera) {
  const std::vector<Camera> cams = twoCameras();
  CloudFuser fuser(cams);
  FusedCloud fused;
  try {
    fuser.fuse({render(cams[0], nullptr), cv::Mat(480, 848, CV_8UC1, cv::Scalar(9))}, fused);
    FAIL() << "an 8-bit image was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("right"), std::string::npos) << e.what();
  }
  EXPECT_THROW(fuser.fuse({render(cams[0], nullptr)}, fused), std::invalid_argument);
}

TEST(CloudFuserTest, TwoDimensionalCamerasAreSkipped) {
  std::vector<Camera> cams = twoCameras();
  cams[1].has_depth = false;
  CloudFuser fuser(cams);
  EXPECT_EQ(fuser.projector(1), nullptr);
  FusedCloud fused;
  fuser.fuse({render(cams[0], nullptr), cv::Mat()}, fused);
  EXPECT_TRUE(fused.complete());
  EXPECT_EQ(fused.status[1], CameraFrameStatus::kNoDepth);
}

TEST(CloudFuserTest, TheFusedCloudDoesNotDependOnTheThreadCount) {
  // The cameras are projected (and voxel-accumulated) in parallel: one thread and several
  // must give the same points, bit for bit, in the same order.
  const std::vector<Camera> cams = twoCameras();
  std::mt19937 rng(11);
  const std::vector<cv::Mat> depth = {render(cams[0], &rng), render(cams[1], &rng)};
  for (double voxel : {0.0, 0.02}) {
    FilterConfig filter;
    filter.crop_world = Aabb{Vec3(-1.5, -1.5, -0.2), Vec3(1.5, 1.5, 1.5)};
    filter.voxel_size = voxel;
    FusedCloud serial, parallel;
    tbb::task_arena one(1), two(2);  // two: the cores of the CI machine
    one.execute([&] { CloudFuser(cams, filter).fuse(depth, serial); });
    two.execute([&] { CloudFuser(cams, filter).fuse(depth, parallel); });
    ASSERT_GT(serial.cloud.size(), 1000u) << "voxel " << voxel;
    ASSERT_EQ(serial.cloud.size(), parallel.cloud.size()) << "voxel " << voxel;
    EXPECT_EQ(serial.valid_depth_pixels, parallel.valid_depth_pixels);
    EXPECT_EQ(serial.cropped_points, parallel.cropped_points);
    for (std::size_t i = 0; i < serial.cloud.size(); ++i) {
      ASSERT_EQ(serial.cloud.xyz[i], parallel.cloud.xyz[i]) << "voxel " << voxel << " point " << i;
      ASSERT_EQ(serial.cloud.camera[i], parallel.cloud.camera[i]) << i;
    }
  }
}

// The ray skip is exact: with a mask, the fused cloud is the same with and without it, point
// for point, whatever the keep box and the crop box. Here with an image 856 pixels wide, so
// every row ends in a partial 16-pixel tile (its pixels go the tile test's scalar path), a
// mask of the floor's cells, its intervals seeded by one noisy frame and tested on another.
TEST(CloudFuserTest, TheRaySkipLeavesTheCloudUnchangedAlsoInPartialTiles) {
  std::vector<Camera> cams = twoCameras();
  for (Camera& c : cams) c.intrinsics.width = 856, c.intrinsics.cx = 428.0;
  constexpr double kLeaf = 0.02;
  CellMask mask;  // the floor: cells z = -1 and 0 (depth noise spreads its points around z = 0)
  mask.leaf = kLeaf;
  mask.lo = {-150, -150, -1};
  mask.dims = {300, 300, 2};
  mask.bits.assign(mask.words(), 0);
  for (int x = -150; x < 150; ++x)
    for (int y = -150; y < 150; ++y)
      for (int z = -1; z <= 0; ++z) mask.set({x, y, z});
  std::mt19937 rng(17);
  const std::vector<cv::Mat> seed = {render(cams[0], &rng), render(cams[1], &rng)};
  const std::vector<cv::Mat> depth = {render(cams[0], &rng), render(cams[1], &rng)};
  const Aabb around_sphere{kSphereCentre - Vec3::Constant(0.5),
                           kSphereCentre + Vec3::Constant(0.5)};
  for (const std::optional<Aabb>& crop :
       {std::optional<Aabb>{},
        std::optional<Aabb>{Aabb{Vec3(-1.2, -1.0, -0.2), Vec3(1.0, 1.2, 1.0)}}}) {
    for (const bool keep : {false, true}) {
      if (keep)
        mask.keepBox(around_sphere);
      else
        mask.keepNone();
      CloudFuser skipping(cams, FilterConfig{crop, kLeaf}), plain(cams, FilterConfig{crop, kLeaf});
      skipping.setMask(&mask);
      plain.setMask(&mask);
      plain.setRaySkip(false);
      FusedCloud a, b;
      skipping.fuse(seed, a);  // builds the intervals
      skipping.fuse(depth, a);
      plain.fuse(depth, b);
      const std::string what = std::string(crop ? "crop" : "no crop") + (keep ? ", keep" : "");
      EXPECT_GT(a.skipped_points, a.masked_points / 2) << what;
      EXPECT_EQ(b.skipped_points, 0u) << what;
      EXPECT_EQ(a.valid_depth_pixels, b.valid_depth_pixels) << what;
      EXPECT_EQ(a.cropped_points, b.cropped_points) << what;
      EXPECT_EQ(a.masked_points, b.masked_points) << what;
      ASSERT_GT(a.cloud.size(), 1000u) << what;
      ASSERT_EQ(a.cloud.size(), b.cloud.size()) << what;
      for (std::size_t i = 0; i < a.cloud.size(); ++i) {
        ASSERT_EQ(a.cloud.xyz[i], b.cloud.xyz[i]) << what << ", point " << i;
        ASSERT_EQ(a.cloud.camera[i], b.cloud.camera[i]) << what << ", point " << i;
      }
    }
  }
}

}  // namespace
}  // namespace sepmon::perception
