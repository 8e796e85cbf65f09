#include "sepmon/perception/depth_to_cloud.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/LU>

#include "sepmon/common/error.hpp"
#include "sepmon/perception/crop_voxel.hpp"
#include "sepmon/perception/pixel_projection.hpp"

namespace sepmon::perception {
namespace {

// pixelToNormalized is accepted when it reproduces the distorted coordinates this closely
// (normalised units: 4e-7 px at fx = 424 px).
constexpr double kUndistortTolerance = 1e-9;

InputError cameraError(const Camera& camera, const std::string& field, const std::string& what) {
  return InputError("camera '" + camera.name + "': " + what, {}, -1, field);
}

bool finitePositive(double v) { return std::isfinite(v) && v > 0.0; }

// True when the radial part r -> r (1 + k1 r^2 + k2 r^4 + k3 r^6) rises on [0, r]: the ray is
// on the model's physical branch, not beyond a fold where distorted points flip through the
// centre (e.g. k1 < 0 far out, where Newton also finds solutions).
bool radialMonotoneUpTo(const Intrinsics& k, double r) {
  constexpr int kSamples = 32;
  for (int i = 1; i <= kSamples; ++i) {
    const double s2 = std::pow(r * i / kSamples, 2);
    if (!(1.0 + s2 * (3.0 * k.k1 + s2 * (5.0 * k.k2 + s2 * 7.0 * k.k3)) > 0.0)) return false;
  }
  return true;
}

}  // namespace

void validateCamera(const Camera& camera) {
  const Intrinsics& k = camera.intrinsics;
  if (k.width <= 0 || k.height <= 0 || k.width > 65535 || k.height > 65535)
    throw cameraError(camera, "width/height", "image size must be positive");
  if (!finitePositive(k.fx)) throw cameraError(camera, "fx", "must be a positive number");
  if (!finitePositive(k.fy)) throw cameraError(camera, "fy", "must be a positive number");
  if (!std::isfinite(k.cx) || !std::isfinite(k.cy))
    throw cameraError(camera, "cx/cy", "must be finite");
  for (double c : {k.k1, k.k2, k.p1, k.p2, k.k3})
    if (!std::isfinite(c)) throw cameraError(camera, "distortion", "must be finite");
  if (!finitePositive(camera.depth_scale))
    throw cameraError(camera, "depth_scale", "must be a positive number");
  const DepthNoiseModel& n = camera.noise;
  if (!(n.min_range >= 0.0) || !(n.max_range > n.min_range) || !std::isfinite(n.max_range))
    throw cameraError(camera, "noise.min_range/max_range", "need 0 <= min_range < max_range");
  if (!camera.T_world_camera.matrix().allFinite())
    throw cameraError(camera, "T_world_camera", "must be finite");
}

DepthProjector::DepthProjector(const Camera& camera) : camera_(camera) {
  validateCamera(camera_);
  const Intrinsics& k = camera_.intrinsics;
  rays_.resize(static_cast<std::size_t>(k.width) * k.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      Vec2 ray = pixelToNormalized(k, Vec2(u, v));
      if (k.hasDistortion()) {
        const Vec2 distorted((u - k.cx) / k.fx, (v - k.cy) / k.fy);
        const bool converged = (distortNormalized(k, ray) - distorted).norm() < kUndistortTolerance;
        if (!converged || !(distortionJacobian(k, ray).determinant() > 0.0) ||
            !radialMonotoneUpTo(k, ray.norm()))
          ray.setConstant(nan);
      }
      rays_[static_cast<std::size_t>(v) * k.width + u] = ray.cast<float>();
    }
  }
  scale_ = static_cast<float>(camera_.depth_scale);
  R_ = camera_.T_world_camera.linear().cast<float>();
  t_ = camera_.T_world_camera.translation().cast<float>();
  // Valid raw range: exactly the raw values whose depth raw * depth_scale lies in
  // [min_range, max_range] (and never 0, the "no data" value).
  const double scale = camera_.depth_scale;
  const auto inRange = [&](double raw) {
    return raw * scale >= camera_.noise.min_range && raw * scale <= camera_.noise.max_range;
  };
  double lo = std::max(1.0, std::ceil(camera_.noise.min_range / scale));
  while (lo > 1.0 && inRange(lo - 1.0)) lo -= 1.0;
  while (lo <= 65535.0 && !inRange(lo)) lo += 1.0;
  double hi = std::min(65535.0, std::floor(camera_.noise.max_range / scale));
  while (hi < 65535.0 && inRange(hi + 1.0)) hi += 1.0;
  while (hi >= lo && !inRange(hi)) hi -= 1.0;
  if (lo > hi) throw cameraError(camera_, "depth_scale", "no 16-bit value lies in the range");
  min_raw_ = static_cast<std::uint16_t>(lo);
  max_raw_ = static_cast<std::uint16_t>(hi);
}

void DepthProjector::validate(const cv::Mat& depth) const {
  if (depth.empty()) throw cameraError(camera_, "depth", "empty depth image");
  if (depth.type() != CV_16UC1)
    throw cameraError(camera_, "depth",
                      "depth image must be 16-bit unsigned, single channel (CV_16UC1), got type " +
                          std::to_string(depth.type()) + " with " +
                          std::to_string(depth.channels()) + " channel(s)");
  const Intrinsics& k = camera_.intrinsics;
  if (depth.cols != k.width || depth.rows != k.height)
    throw cameraError(camera_, "depth",
                      "depth image is " + std::to_string(depth.cols) + "x" +
                          std::to_string(depth.rows) + ", the camera is " +
                          std::to_string(k.width) + "x" + std::to_string(k.height));
}

void DepthProjector::toCameraCloud(const cv::Mat& depth, std::uint8_t camera_index, bool organised,
                                   PointCloud& out) const {
  validate(depth);
  const Intrinsics& k = camera_.intrinsics;
  const float scale = static_cast<float>(camera_.depth_scale);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.clear();
  out.resize(static_cast<std::size_t>(k.width) * k.height);
  std::size_t n = 0;
  for (int v = 0; v < k.height; ++v) {
    const std::uint16_t* row = depth.ptr<std::uint16_t>(v);
    const Eigen::Vector2f* rays = &rays_[static_cast<std::size_t>(v) * k.width];
    for (int u = 0; u < k.width; ++u) {
      const std::uint16_t raw = row[u];
      const bool valid = raw >= min_raw_ && raw <= max_raw_ && std::isfinite(rays[u].x());
      if (!valid && !organised) continue;
      const float z = raw * scale;
      out.xyz[n] = valid ? Vec3f(rays[u].x() * z, rays[u].y() * z, z) : Vec3f(nan, nan, nan);
      out.camera[n] = camera_index;
      ++n;
    }
  }
  out.resize(n);
  if (organised) {
    out.width = k.width;
    out.height = k.height;
  }
}

FloatCrop::FloatCrop(const Aabb* box)
    : lo(box ? Vec3f(box->min.cast<float>())
             : Vec3f::Constant(-std::numeric_limits<float>::infinity())),
      hi(box ? Vec3f(box->max.cast<float>())
             : Vec3f::Constant(std::numeric_limits<float>::infinity())) {}

std::size_t DepthProjector::appendWorld(const cv::Mat& depth, std::uint8_t camera_index,
                                        const Aabb* crop_world, PointCloud& out) const {
  return appendWorld(depth, camera_index, crop_world, nullptr, out).valid;
}

AppendCounts DepthProjector::appendWorld(const cv::Mat& depth, std::uint8_t camera_index,
                                         const Aabb* crop_world, const RaySkip* skip,
                                         PointCloud& out) const {
  validate(depth);
  if (out.isOrganised())
    throw std::invalid_argument("DepthProjector::appendWorld: output cloud is organised");
  const Intrinsics& k = camera_.intrinsics;
  const FloatCrop crop(crop_world);
  const std::size_t pixels = static_cast<std::size_t>(k.width) * k.height;
  const bool skipping = skip != nullptr && skip->lo.size() == pixels;
  const float nan = std::numeric_limits<float>::quiet_NaN();

  std::size_t n = out.size();
  out.resize(n + pixels);
  Vec3f* xyz = out.xyz.data();
  std::uint8_t* cam = out.camera.data();
  AppendCounts counts;
  bool marked = false;  // the last output is a marker (one stands for a run of skipped pixels)
  for (int v = 0; v < k.height; ++v) {
    const std::uint16_t* row = depth.ptr<std::uint16_t>(v);
    const std::size_t row0 = static_cast<std::size_t>(v) * k.width;
    for (int u = 0; u < k.width; ++u) {
      const std::uint16_t raw = row[u];
      const std::size_t pixel = row0 + static_cast<std::size_t>(u);
      const Eigen::Vector2f& ray = rays_[pixel];
      if (raw < min_raw_ || raw > max_raw_ || !std::isfinite(ray.x())) continue;
      ++counts.valid;
      const bool in_interval = skipping && raw >= skip->lo[pixel] && raw <= skip->hi[pixel];
      // In its interval the point is in a masked cell (and in the crop box); where its ray can
      // reach the keep box, the cell the grid puts it in decides whether the grid drops it.
      const bool near_keep = in_interval && !skip->all_rays && ray.x() >= skip->keep_x_min &&
                             ray.x() <= skip->keep_x_max && ray.y() >= skip->keep_y_min &&
                             ray.y() <= skip->keep_y_max;
      const Vec3f p = in_interval && !near_keep ? Vec3f::Zero() : worldPoint(pixel, raw);
      std::array<int, 3> cell;
      if (in_interval &&
          (!near_keep || (skip->grid->findCell(p, cell) && skip->mask->drops(cell)))) {
        ++counts.cropped;
        ++counts.skipped;
        if (!marked) {
          xyz[n] = Vec3f(nan, nan, nan);
          cam[n] = kMaskedMarker;
          ++n;
          marked = true;
        }
        continue;
      }
      if (!crop.contains(p)) continue;
      ++counts.cropped;
      xyz[n] = p;
      cam[n] = camera_index;
      ++n;
      marked = false;
    }
  }
  out.resize(n);
  return counts;
}

}  // namespace sepmon::perception
