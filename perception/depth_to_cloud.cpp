#include "sepmon/perception/depth_to_cloud.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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
  const float inf = std::numeric_limits<float>::infinity();
  tile_rays_.assign(static_cast<std::size_t>(tilesPerRow()) * k.height, {inf, -inf, inf, -inf});
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector2f& r = rays_[static_cast<std::size_t>(v) * k.width + u];
      if (!std::isfinite(r.x()) || !std::isfinite(r.y())) continue;
      TileRays& t = tile_rays_[static_cast<std::size_t>(v) * tilesPerRow() + u / kTile];
      t.x_min = std::min(t.x_min, r.x()), t.x_max = std::max(t.x_max, r.x());
      t.y_min = std::min(t.y_min, r.y()), t.y_max = std::max(t.y_max, r.y());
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

void DepthProjector::cropRange(std::size_t pixel, const FloatCrop& crop, std::uint16_t& lo,
                               std::uint16_t& hi) const {
  lo = 0, hi = 65535;
  const Eigen::Vector2f& r = rays_[pixel];
  if (!std::isfinite(r.x()) || !std::isfinite(r.y())) return;
  // The point at camera depth z is z d + t (exactly, from the float ray, rotation, translation).
  const Vec3 d = R_.cast<double>() * Vec3(r.x(), r.y(), 1.0);
  const Vec3 t = t_.cast<double>();
  constexpr double kMargin = 1e-3;  // m
  double z_lo = 0.0, z_hi = INFINITY;
  for (int a = 0; a < 3; ++a) {
    const double box_lo = static_cast<double>(crop.lo[a]) - kMargin;
    const double box_hi = static_cast<double>(crop.hi[a]) + kMargin;
    if (d[a] == 0.0) {
      if (!(t[a] >= box_lo && t[a] <= box_hi)) z_hi = -INFINITY;
      continue;
    }
    const double z0 = (box_lo - t[a]) / d[a], z1 = (box_hi - t[a]) / d[a];
    z_lo = std::max(z_lo, std::min(z0, z1));
    z_hi = std::min(z_hi, std::max(z0, z1));
  }
  if (!(z_lo <= z_hi)) {
    lo = 1, hi = 0;
    return;
  }
  const double scale = scale_;
  lo = static_cast<std::uint16_t>(std::clamp(std::floor(z_lo / scale) - 1.0, 0.0, 65535.0));
  hi = static_cast<std::uint16_t>(std::clamp(std::ceil(z_hi / scale) + 1.0, 0.0, 65535.0));
}

std::size_t DepthProjector::appendWorld(const cv::Mat& depth, std::uint8_t camera_index,
                                        const Aabb* crop_world, PointCloud& out) const {
  return appendWorld(depth, camera_index, crop_world, nullptr, out).valid;
}

namespace {

// Bits of a tile's pixels (bit j = pixel j, n <= 16): `skipped`, valid raw depth inside the
// pixel's interval and outside [near_min, near_max] (where the point may be in the keep box);
// `cropped`, valid raw depth outside the pixel's crop range; `other`, the other valid raw
// depths. The remaining pixels have an invalid raw depth and are left out.
struct TileBits {
  std::uint32_t skipped = 0, cropped = 0, other = 0;
};

// Set bits of a 16-bit word (no popcnt instruction in the x86-64 baseline: this is what the
// compiler's call would do, inline).
int bitCount16(std::uint32_t x) {
  x = x - ((x >> 1) & 0x5555u);
  x = (x & 0x3333u) + ((x >> 2) & 0x3333u);
  x = (x + (x >> 4)) & 0x0f0fu;
  return static_cast<int>((x + (x >> 8)) & 0x1fu);
}

TileBits tileBits(const std::uint16_t* raw, const std::uint16_t* lo, const std::uint16_t* hi,
                  const std::uint16_t* crop_lo, const std::uint16_t* crop_hi, int n,
                  std::uint16_t min_raw, std::uint16_t max_raw, std::uint16_t near_min,
                  std::uint16_t near_max) {
  TileBits bits;
#if defined(__SSE2__)
  if (n == 16) {
    // a >= b for unsigned 16-bit lanes: the saturating b - a is 0.
    const __m128i zero = _mm_setzero_si128();
    const auto ge = [&](__m128i x, __m128i y) {
      return _mm_cmpeq_epi16(_mm_subs_epu16(y, x), zero);
    };
    const __m128i vmin = _mm_set1_epi16(static_cast<short>(min_raw));
    const __m128i vmax = _mm_set1_epi16(static_cast<short>(max_raw));
    const __m128i vnear_min = _mm_set1_epi16(static_cast<short>(near_min));
    const __m128i vnear_max = _mm_set1_epi16(static_cast<short>(near_max));
    __m128i in[2], valid[2], inside[2];
    for (int h = 0; h < 2; ++h) {
      const auto load = [&](const std::uint16_t* x) {
        return _mm_loadu_si128(reinterpret_cast<const __m128i*>(x + 8 * h));
      };
      const __m128i r = load(raw);
      valid[h] = _mm_and_si128(ge(r, vmin), ge(vmax, r));
      const __m128i near = _mm_and_si128(ge(r, vnear_min), ge(vnear_max, r));
      in[h] = _mm_andnot_si128(
          near, _mm_and_si128(valid[h], _mm_and_si128(ge(r, load(lo)), ge(load(hi), r))));
      inside[h] = _mm_and_si128(ge(r, load(crop_lo)), ge(load(crop_hi), r));
    }
    const auto bitsOf = [](__m128i a, __m128i b) {
      return static_cast<std::uint32_t>(_mm_movemask_epi8(_mm_packs_epi16(a, b)));
    };
    bits.skipped = bitsOf(in[0], in[1]);
    const std::uint32_t rest = bitsOf(valid[0], valid[1]) & ~bits.skipped;
    bits.other = rest & bitsOf(inside[0], inside[1]);
    bits.cropped = rest & ~bits.other;
    return bits;
  }
#endif
  for (int j = 0; j < n; ++j) {
    const bool valid = raw[j] >= min_raw && raw[j] <= max_raw;
    const bool near = raw[j] >= near_min && raw[j] <= near_max;
    const bool in = valid && !near && raw[j] >= lo[j] && raw[j] <= hi[j];
    const bool inside = raw[j] >= crop_lo[j] && raw[j] <= crop_hi[j];
    bits.skipped |= static_cast<std::uint32_t>(in) << j;
    bits.cropped |= static_cast<std::uint32_t>(valid && !in && !inside) << j;
    bits.other |= static_cast<std::uint32_t>(valid && !in && inside) << j;
  }
  return bits;
}

}  // namespace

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
  const auto markSkipped = [&](std::size_t count) {
    counts.valid += count;
    counts.cropped += count;
    counts.skipped += count;
    if (count == 0 || marked) return;
    xyz[n] = Vec3f(nan, nan, nan);
    cam[n] = kMaskedMarker;
    ++n;
    marked = true;
  };
  const auto onePixel = [&](std::size_t pixel, std::uint16_t raw) {
    const Eigen::Vector2f& ray = rays_[pixel];
    if (raw < min_raw_ || raw > max_raw_ || !std::isfinite(ray.x())) return;
    const bool in_interval = skipping && raw >= skip->lo[pixel] && raw <= skip->hi[pixel];
    // In its interval the point is in a masked cell (and in the crop box); where its ray can
    // reach the keep box, the cell the grid puts it in decides whether the grid drops it.
    const bool near_keep = in_interval && !skip->all_rays && raw >= skip->keep_raw_min &&
                           raw <= skip->keep_raw_max && ray.x() >= skip->keep_x_min &&
                           ray.x() <= skip->keep_x_max && ray.y() >= skip->keep_y_min &&
                           ray.y() <= skip->keep_y_max;
    const Vec3f p = in_interval && !near_keep ? Vec3f::Zero() : worldPoint(pixel, raw);
    std::array<int, 3> cell;
    if (in_interval && (!near_keep || (skip->grid->findCell(p, cell) && skip->mask->drops(cell)))) {
      markSkipped(1);
      return;
    }
    ++counts.valid;
    if (!crop.contains(p)) return;
    ++counts.cropped;
    xyz[n] = p;
    cam[n] = camera_index;
    ++n;
    marked = false;
  };
  // A tile's rays all miss the keep rectangle (an all-NaN tile has an empty box and misses it:
  // its pixels have no interval, so none is skipped).
  const auto missesKeep = [&](const TileRays& r) {
    return r.x_max < skip->keep_x_min || r.x_min > skip->keep_x_max || r.y_max < skip->keep_y_min ||
           r.y_min > skip->keep_y_max;
  };
  const int tiles = tilesPerRow();
  for (int v = 0; v < k.height; ++v) {
    const std::uint16_t* row = depth.ptr<std::uint16_t>(v);
    const std::size_t row0 = static_cast<std::size_t>(v) * k.width;
    for (int t = 0; t < tiles; ++t) {
      const int u0 = t * kTile, u1 = std::min(k.width, u0 + kTile);
      const std::size_t p0 = row0 + static_cast<std::size_t>(u0);
      // Every pixel in its interval is skipped unprojected, but where the tile's rays may reach
      // the keep box at the pixel's depth; the others go the per-pixel way, in image order (the
      // markers depend on it).
      if (skipping) {
        const bool far =
            skip->all_rays || missesKeep(tile_rays_[static_cast<std::size_t>(v) * tiles + t]);
        TileBits bits = tileBits(row + u0, &skip->lo[p0], &skip->hi[p0], &skip->crop_lo[p0],
                                 &skip->crop_hi[p0], u1 - u0, min_raw_, max_raw_,
                                 far ? 1 : skip->keep_raw_min, far ? 0 : skip->keep_raw_max);
        counts.valid += static_cast<std::size_t>(bitCount16(bits.cropped));
        while (bits.other != 0) {
          const int j = __builtin_ctz(bits.other);
          const std::uint32_t before = (std::uint32_t{1} << j) - 1;
          markSkipped(static_cast<std::size_t>(bitCount16(bits.skipped & before)));
          bits.skipped &= ~before;
          bits.other &= bits.other - 1;
          onePixel(p0 + static_cast<std::size_t>(j), row[u0 + j]);
        }
        markSkipped(static_cast<std::size_t>(bitCount16(bits.skipped)));
        continue;
      }
      for (int u = u0; u < u1; ++u) onePixel(row0 + static_cast<std::size_t>(u), row[u]);
    }
  }
  out.resize(n);
  return counts;
}

}  // namespace sepmon::perception
