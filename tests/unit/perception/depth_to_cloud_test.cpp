// Depth image -> camera/world points against the pinhole formula, pixel by pixel.
#include "sepmon/perception/depth_to_cloud.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/core.hpp>

#include "sepmon/common/error.hpp"

namespace sepmon::perception {
namespace {

Camera testCamera() {
  Camera c;
  c.name = "left";
  c.intrinsics.width = 848;
  c.intrinsics.height = 480;
  c.intrinsics.fx = 421.5;
  c.intrinsics.fy = 423.0;
  c.intrinsics.cx = 425.3;
  c.intrinsics.cy = 238.7;
  c.depth_scale = 0.001;
  c.noise.min_range = 0.2;
  c.noise.max_range = 6.0;
  return c;
}

// Random depths 0 .. 7 m (raw mm) with 10 % holes: covers "no data" and both range limits.
cv::Mat randomDepth(int width, int height, unsigned seed) {
  cv::Mat depth(height, width, CV_16UC1);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> raw(0, 7000);
  std::bernoulli_distribution hole(0.1);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
      depth.at<std::uint16_t>(v, u) = hole(rng) ? 0 : static_cast<std::uint16_t>(raw(rng));
  return depth;
}

bool inRange(const Camera& c, std::uint16_t raw) {
  const double z = raw * c.depth_scale;
  return raw != 0 && z >= c.noise.min_range && z <= c.noise.max_range;
}

// Independent Brown–Conrady forward model (OpenCV's formula) for the reprojection checks.
Vec2 pixelOf(const Intrinsics& k, const Vec3& p) {
  const double x = p.x() / p.z(), y = p.y() / p.z();
  const double r2 = x * x + y * y;
  const double radial = 1 + k.k1 * r2 + k.k2 * r2 * r2 + k.k3 * r2 * r2 * r2;
  const double xd = x * radial + 2 * k.p1 * x * y + k.p2 * (r2 + 2 * x * x);
  const double yd = y * radial + k.p1 * (r2 + 2 * y * y) + 2 * k.p2 * x * y;
  return {k.fx * xd + k.cx, k.fy * yd + k.cy};
}

// float32 keeps 24 bits: x = ray * z with |p| <= 6 m * 1.5 (ray length at the corner) carries
// a rounding error of a few 1e-7 m; 1e-5 m bounds it with a wide margin.
constexpr double kFloatTolerance = 1e-5;

TEST(DepthProjectorTest, MatchesThePinholeFormulaAtEveryPixel) {
  const Camera cam = testCamera();
  const DepthProjector projector(cam);
  const cv::Mat depth = randomDepth(cam.intrinsics.width, cam.intrinsics.height, 1);
  PointCloud cloud;
  projector.toCameraCloud(depth, 3, /*organised=*/true, cloud);
  ASSERT_EQ(cloud.width, cam.intrinsics.width);
  ASSERT_EQ(cloud.height, cam.intrinsics.height);
  ASSERT_EQ(cloud.size(), static_cast<std::size_t>(848 * 480));
  const Intrinsics& k = cam.intrinsics;
  std::size_t valid = 0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::uint16_t raw = depth.at<std::uint16_t>(v, u);
      const Vec3f& p = cloud.xyz[static_cast<std::size_t>(v) * k.width + u];
      EXPECT_EQ(cloud.camera[static_cast<std::size_t>(v) * k.width + u], 3);
      if (!inRange(cam, raw)) {
        ASSERT_FALSE(PointCloud::isValid(p)) << "pixel " << u << "," << v << " raw " << raw;
        continue;
      }
      ++valid;
      const double z = raw * cam.depth_scale;
      const Vec3 expected((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
      ASSERT_LT((p.cast<double>() - expected).norm(), kFloatTolerance) << "pixel " << u << "," << v;
    }
  }
  // Raw values are uniform on 0..7000 with 10 % holes: about 0.9 * 5801/7001 of the pixels
  // are in range; the count must match the unorganised output exactly.
  PointCloud compact;
  projector.toCameraCloud(depth, 3, /*organised=*/false, compact);
  EXPECT_EQ(compact.size(), valid);
  EXPECT_FALSE(compact.isOrganised());
  EXPECT_NEAR(static_cast<double>(valid) / (848 * 480), 0.9 * 5801.0 / 7001.0, 0.01);
}

TEST(DepthProjectorTest, DistortedRaysReprojectToTheirPixel) {
  Camera cam = testCamera();
  cam.intrinsics.k1 = -0.055;
  cam.intrinsics.k2 = 0.064;
  cam.intrinsics.p1 = 0.0008;
  cam.intrinsics.p2 = -0.0011;
  cam.intrinsics.k3 = -0.02;
  const DepthProjector projector(cam);
  const cv::Mat depth = randomDepth(cam.intrinsics.width, cam.intrinsics.height, 2);
  PointCloud cloud;
  projector.toCameraCloud(depth, 0, true, cloud);
  const Intrinsics& k = cam.intrinsics;
  double worst_px = 0.0, largest_shift_px = 0.0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::uint16_t raw = depth.at<std::uint16_t>(v, u);
      const Vec3f& p = cloud.xyz[static_cast<std::size_t>(v) * k.width + u];
      // This mild lens is invertible over the whole image: every in-range pixel is valid.
      ASSERT_EQ(PointCloud::isValid(p), inRange(cam, raw)) << u << "," << v;
      if (!inRange(cam, raw)) continue;
      ASSERT_NEAR(p.z(), raw * cam.depth_scale, kFloatTolerance);
      const Vec2 pixel = pixelOf(k, p.cast<double>());
      worst_px = std::max(worst_px, (pixel - Vec2(u, v)).norm());
      const Vec2 pinhole(k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy);
      largest_shift_px = std::max(largest_shift_px, (pinhole - Vec2(u, v)).norm());
    }
  }
  // Float rays: relative error ~6e-8 of a ray of length <= 1.5 -> ~1e-4 px at fx = 422 px.
  EXPECT_LT(worst_px, 1e-3);
  // ... while ignoring the distortion would be off by many pixels at the image border.
  EXPECT_GT(largest_shift_px, 5.0);
}

TEST(DepthProjectorTest, PixelsWhereTheLensModelFoldsAreInvalid) {
  Camera cam = testCamera();
  cam.intrinsics.k1 = -0.5;  // r_d = r (1 - 0.5 r^2) peaks at 0.544: the corners (r_d 1.15)
                             // have no undistorted ray
  const DepthProjector projector(cam);
  cv::Mat depth(cam.intrinsics.height, cam.intrinsics.width, CV_16UC1, cv::Scalar(1500));
  PointCloud cloud;
  projector.toCameraCloud(depth, 0, true, cloud);
  EXPECT_FALSE(PointCloud::isValid(cloud.xyz[0]));  // corner
  const std::size_t centre = 240 * 848 + 424;
  EXPECT_TRUE(PointCloud::isValid(cloud.xyz[centre]));
  const Intrinsics& k = cam.intrinsics;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!PointCloud::isValid(cloud.xyz[i])) continue;
    const Vec2 pixel = pixelOf(k, cloud.xyz[i].cast<double>());
    ASSERT_LT((pixel - Vec2(i % 848, i / 848)).norm(), 1e-3) << i;
    // On the physical branch: r (1 - 0.5 r^2) rises only up to r = sqrt(2/3). Beyond it
    // Newton finds "solutions" flipped through the centre; they must not be used.
    const double r = cloud.xyz[i].head<2>().norm() / cloud.xyz[i].z();
    ASSERT_LT(r, std::sqrt(2.0 / 3.0)) << i;
  }
}

// testCamera() tilted about an oblique axis and moved off the origin.
Camera tiltedCamera() {
  Camera cam = testCamera();
  cam.T_world_camera = Isometry3::Identity();
  cam.T_world_camera.rotate(Eigen::AngleAxisd(0.7, Vec3(0.3, -1.0, 0.2).normalized()));
  cam.T_world_camera.pretranslate(Vec3(1.5, -0.4, 2.2));
  return cam;
}

TEST(DepthProjectorTest, WorldPointsAreTheCameraPointsMovedByTheCameraPose) {
  const Camera cam = tiltedCamera();
  const DepthProjector projector(cam);
  const cv::Mat depth = randomDepth(cam.intrinsics.width, cam.intrinsics.height, 3);
  PointCloud camera_frame, world;
  projector.toCameraCloud(depth, 1, false, camera_frame);
  const std::size_t valid = projector.appendWorld(depth, 1, nullptr, world);
  ASSERT_EQ(valid, camera_frame.size());
  ASSERT_EQ(world.size(), camera_frame.size());
  for (std::size_t i = 0; i < world.size(); ++i) {
    const Vec3 expected = cam.T_world_camera * camera_frame.xyz[i].cast<double>();
    ASSERT_LT((world.xyz[i].cast<double>() - expected).norm(), 2 * kFloatTolerance) << i;
    ASSERT_EQ(world.camera[i], 1);
  }
  // The crop keeps exactly the points inside the box, and still counts every valid pixel.
  const Aabb box{Vec3(0.5, -1.0, 0.0), Vec3(3.0, 1.0, 4.0)};
  PointCloud cropped;
  EXPECT_EQ(projector.appendWorld(depth, 1, &box, cropped), valid);
  std::size_t inside = 0;
  for (const Vec3f& p : world.xyz) inside += box.contains(p) ? 1 : 0;
  EXPECT_EQ(cropped.size(), inside);
  EXPECT_GT(inside, 1000u);
  EXPECT_LT(inside, world.size());
}

// The ray skip leaves out unprojected the depths outside a pixel's crop range, so the range
// must hold every raw depth whose float point the crop keeps. Checked at every raw depth for a
// pixel sample of a tilted camera, with the box's faces crossed by the rays; and the range is
// no wider than the exact slab plus its 1 mm margin and one raw unit each side.
TEST(DepthProjectorTest, TheCropRangeHoldsEveryDepthTheCropKeeps) {
  const Camera cam = tiltedCamera();
  const DepthProjector projector(cam);
  // A 1.2 m box 3 m down the optical axis: most rays miss it, and those through it cross faces
  // at every slant.
  const Vec3 centre = cam.T_world_camera * Vec3(0.2, -0.1, 3.0);
  const Aabb box{centre - Vec3::Constant(0.6), centre + Vec3::Constant(0.6)};
  const FloatCrop crop(&box);
  const int width = cam.intrinsics.width;
  std::size_t kept = 0, empty = 0;
  for (int v = 0; v < cam.intrinsics.height; v += 7) {
    for (int u = 0; u < width; u += 5) {
      const std::size_t pixel = static_cast<std::size_t>(v) * width + u;
      std::uint16_t lo = 0, hi = 0;
      projector.cropRange(pixel, crop, lo, hi);
      empty += lo > hi ? 1 : 0;
      int first = -1;
      for (int raw = 1; raw <= 7000; ++raw) {
        if (!crop.contains(projector.worldPoint(pixel, static_cast<std::uint16_t>(raw)))) continue;
        ASSERT_TRUE(raw >= lo && raw <= hi) << "pixel " << pixel << " raw " << raw;
        if (first < 0) first = raw;
        ++kept;
      }
      // Tight: the range's ends lie within the 1 mm margin plus the outward rounding (two raw
      // units, 2 mm along z, up to 3 mm along a corner ray) of the box.
      const auto gap = [&](std::uint16_t raw) {
        const Vec3 p = projector.worldPoint(pixel, raw).cast<double>();
        return (box.min - p).cwiseMax(p - box.max).cwiseMax(0.0).norm();
      };
      if (first >= 0) {
        EXPECT_LT(gap(lo), 4e-3) << pixel;
        EXPECT_LT(gap(hi), 4e-3) << pixel;
      }
    }
  }
  EXPECT_GT(kept, 100000u);  // the box is crossed by many rays...
  EXPECT_GT(empty, 5000u);   // ...and missed by most
}

TEST(DepthProjectorTest, RejectsImagesOfTheWrongTypeOrSize) {
  const DepthProjector projector(testCamera());
  PointCloud cloud;
  const auto expectInputError = [&](const cv::Mat& m, const std::string& what) {
    try {
      projector.toCameraCloud(m, 0, false, cloud);
      ADD_FAILURE() << "no error for " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("left"), std::string::npos) << e.what();
      EXPECT_EQ(e.field(), "depth");
    }
  };
  expectInputError(cv::Mat(480, 640, CV_16UC1, cv::Scalar(1000)), "wrong size");
  expectInputError(cv::Mat(480, 848, CV_8UC1, cv::Scalar(100)), "8-bit");
  expectInputError(cv::Mat(480, 848, CV_32FC1, cv::Scalar(1.0)), "float");
  expectInputError(cv::Mat(480, 848, CV_16UC3, cv::Scalar(1000)), "3 channels");
  expectInputError(cv::Mat(), "empty");
}

TEST(DepthProjectorTest, RejectsUnusableCameras) {
  Camera bad = testCamera();
  bad.intrinsics.fx = 0.0;
  EXPECT_THROW(DepthProjector{bad}, InputError);
  bad = testCamera();
  bad.depth_scale = -0.001;
  EXPECT_THROW(DepthProjector{bad}, InputError);
  bad = testCamera();
  bad.noise.max_range = 0.1;  // below min_range
  EXPECT_THROW(DepthProjector{bad}, InputError);
  bad = testCamera();
  bad.intrinsics.width = 0;
  EXPECT_THROW(DepthProjector{bad}, InputError);
}

TEST(DepthProjectorTest, RangeLimitsAreInclusiveAtTheRawValue) {
  Camera cam = testCamera();
  cam.intrinsics.width = 4;
  cam.intrinsics.height = 1;
  cam.intrinsics.cx = 2;
  cam.intrinsics.cy = 0;
  const DepthProjector projector(cam);
  cv::Mat depth(1, 4, CV_16UC1);
  depth.at<std::uint16_t>(0, 0) = 199;   // 0.199 m < min_range
  depth.at<std::uint16_t>(0, 1) = 200;   // = min_range
  depth.at<std::uint16_t>(0, 2) = 6000;  // = max_range
  depth.at<std::uint16_t>(0, 3) = 6001;  // > max_range
  PointCloud cloud;
  projector.toCameraCloud(depth, 0, true, cloud);
  EXPECT_FALSE(PointCloud::isValid(cloud.xyz[0]));
  EXPECT_TRUE(PointCloud::isValid(cloud.xyz[1]));
  EXPECT_TRUE(PointCloud::isValid(cloud.xyz[2]));
  EXPECT_FALSE(PointCloud::isValid(cloud.xyz[3]));
}

}  // namespace
}  // namespace sepmon::perception
