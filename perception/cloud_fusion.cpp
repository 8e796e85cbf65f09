#include "sepmon/perception/cloud_fusion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <tbb/parallel_for.h>

namespace sepmon::perception {

const char* toString(CameraFrameStatus status) {
  switch (status) {
    case CameraFrameStatus::kOk:
      return "ok";
    case CameraFrameStatus::kMissing:
      return "missing";
    case CameraFrameStatus::kNoDepth:
      return "no-depth";
  }
  return "?";
}

bool FusedCloud::complete() const {
  for (CameraFrameStatus s : status)
    if (s == CameraFrameStatus::kMissing) return false;
  return !status.empty();
}

void FusedCloud::clear() {
  cloud.clear();
  status.clear();
  valid_depth_pixels = 0;
  cropped_points = 0;
  masked_points = 0;
  skipped_points = 0;
}

CloudFuser::CloudFuser(const std::vector<Camera>& cameras, FilterConfig config)
    : cameras_(cameras), filter_(std::move(config)) {
  if (cameras_.size() >= kNoCamera)
    throw std::invalid_argument("CloudFuser: at most 254 cameras, got " +
                                std::to_string(cameras_.size()));
  projectors_.resize(cameras_.size());
  for (std::size_t i = 0; i < cameras_.size(); ++i)
    if (cameras_[i].has_depth) projectors_[i].emplace(cameras_[i]);
  per_camera_.resize(cameras_.size());
  counts_.resize(cameras_.size());
  skip_.resize(cameras_.size());
  skip_built_for_.assign(cameras_.size(), nullptr);
}

void CloudFuser::setMask(const CellMask* mask) {
  filter_.setMask(mask);
  std::fill(skip_built_for_.begin(), skip_built_for_.end(), nullptr);
}

void CloudFuser::setRaySkip(bool on) { ray_skip_ = on; }

namespace {
// Raw depths checked on either side of the seed's: at least 6 cm at the D435's 1 mm, and
// three standard deviations of the camera's depth noise at the seed's depth (σ_z grows as z²:
// 3.4 cm at 3 m for the bundled cameras, 9.4 cm at 5 m). Narrower intervals leave most far
// background pixels unskipped in the next frame's noise.
constexpr int kSkipReach = 60;
constexpr double kSkipSigmas = 3.0;

// The tests appendWorld and the voxel grid apply to a pixel's point at a raw depth, on the
// same float point: inside the crop box, in a masked cell.
class SkipTest {
 public:
  SkipTest(const DepthProjector& projector, const VoxelGrid& grid, const Aabb* crop)
      : projector_(projector), grid_(grid), mask_(*grid.mask()), crop_(crop) {}
  bool operator()(std::size_t pixel, int raw) const {
    std::array<int, 3> cell;
    return cellOf(pixel, raw, cell) && mask_.masked(cell);
  }
  // The grid cell of the point, false when the crop box or the grid leaves it out.
  bool cellOf(std::size_t pixel, int raw, std::array<int, 3>& cell) const {
    const Vec3f p = projector_.worldPoint(pixel, static_cast<std::uint16_t>(raw));
    return crop_.contains(p) && grid_.findCell(p, cell);
  }
  bool masked(const std::array<int, 3>& cell) const { return mask_.masked(cell); }
  int minRaw() const { return projector_.minRaw(); }
  int maxRaw() const { return projector_.maxRaw(); }

 private:
  const DepthProjector& projector_;
  const VoxelGrid& grid_;
  const CellMask& mask_;
  const FloatCrop crop_;
};

// Moves one end of a pixel's interval outwards (step −1: lo, +1: hi) while the depths pass,
// up to `last` or the end of the valid range. Every depth is tested; consecutive depths
// mostly fall in the same cell, whose mask bit is then not looked up again.
void growEnd(const SkipTest& test, std::size_t pixel, int step, int last, std::uint16_t& end) {
  int e = end;
  std::array<int, 3> seen{}, cell;
  bool have_seen = false;
  for (int d = e + step; e != last && d >= test.minRaw() && d <= test.maxRaw(); d += step) {
    if (!test.cellOf(pixel, d, cell)) break;
    if (!have_seen || cell != seen) {
      if (!test.masked(cell)) break;
      seen = cell;
      have_seen = true;
    }
    e = d;
  }
  end = static_cast<std::uint16_t>(e);
}

}  // namespace

void CloudFuser::buildRaySkip(std::size_t i, const cv::Mat& depth) {
  const DepthProjector& projector = *projectors_[i];
  const std::optional<Aabb>& box = filter_.config().crop_world;
  const SkipTest skippable(projector, *filter_.voxelGrid(), box ? &*box : nullptr);
  const int width = depth.cols;
  RaySkip& skip = skip_[i];
  skip.lo.assign(static_cast<std::size_t>(width) * depth.rows, 1);
  skip.hi.assign(skip.lo.size(), 0);
  skip.crop_lo.resize(skip.lo.size());
  skip.crop_hi.resize(skip.lo.size());
  const FloatCrop crop(box ? &*box : nullptr);
  const int min_raw = projector.minRaw(), max_raw = projector.maxRaw();
  const Camera& camera = cameras_[i];
  const auto reachAt = [&](int raw) {
    const double z = raw * camera.depth_scale;
    const double sigma = camera.noise.sigmaZ(z, camera.intrinsics.fx) / camera.depth_scale;
    return std::max(kSkipReach, static_cast<int>(std::ceil(kSkipSigmas * sigma)));
  };
  tbb::parallel_for(0, depth.rows, [&](int v) {
    const std::uint16_t* row = depth.ptr<std::uint16_t>(v);
    for (int u = 0; u < width; ++u) {
      const int r0 = row[u];
      const std::size_t pixel = static_cast<std::size_t>(v) * width + u;
      projector.cropRange(pixel, crop, skip.crop_lo[pixel], skip.crop_hi[pixel]);
      if (r0 < min_raw || r0 > max_raw || !std::isfinite(projector.ray(u, v).x())) continue;
      // The seed's own cell may be one the mask leaves (it straddles the background's band):
      // then the nearest skippable depth within a quarter of the reach seeds the run.
      int seed = -1;
      for (int d = 0; d <= kSkipReach / 4 && seed < 0; ++d) {
        if (r0 - d >= min_raw && skippable(pixel, r0 - d))
          seed = r0 - d;
        else if (d > 0 && r0 + d <= max_raw && skippable(pixel, r0 + d))
          seed = r0 + d;
      }
      if (seed < 0) continue;
      skip.lo[pixel] = skip.hi[pixel] = static_cast<std::uint16_t>(seed);
      const int reach = reachAt(r0);
      growEnd(skippable, pixel, -1, std::min(seed, r0 - reach), skip.lo[pixel]);
      growEnd(skippable, pixel, +1, std::max(seed, r0 + reach), skip.hi[pixel]);
    }
  });
  skip_built_for_[i] = filter_.voxelGrid()->mask();
}

void CloudFuser::keepRays(std::size_t i) {
  RaySkip& skip = skip_[i];
  // A point off its ray by float rounding (≈ 1e-6 m) stays outside the box widened by 1 cm.
  const std::optional<Aabb> keep = filter_.voxelGrid()->mask()->keptWorldBox(0.01);
  skip.grid = filter_.voxelGrid();
  skip.mask = filter_.voxelGrid()->mask();
  skip.all_rays = !keep;
  skip.keep_raw_min = 0;  // every depth until the box's slab is known
  skip.keep_raw_max = 65535;
  if (!keep) return;
  const Isometry3 T_camera_world = cameras_[i].T_world_camera.inverse();
  double x_min = INFINITY, x_max = -INFINITY, y_min = INFINITY, y_max = -INFINITY;
  double z_min = INFINITY, z_max = -INFINITY;
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner((c & 1) ? keep->max.x() : keep->min.x(),
                      (c & 2) ? keep->max.y() : keep->min.y(),
                      (c & 4) ? keep->max.z() : keep->min.z());
    const Vec3 q = T_camera_world * corner;
    if (!(q.z() > 1e-3)) {  // the box reaches behind the camera: every ray may reach it
      skip.keep_x_min = skip.keep_y_min = -INFINITY;
      skip.keep_x_max = skip.keep_y_max = INFINITY;
      return;
    }
    // The box is convex and in front of the camera: its rays' (x/z, y/z) lie in the hull of
    // the corners' images.
    x_min = std::min(x_min, q.x() / q.z()), x_max = std::max(x_max, q.x() / q.z());
    y_min = std::min(y_min, q.y() / q.z()), y_max = std::max(y_max, q.y() / q.z());
    z_min = std::min(z_min, q.z()), z_max = std::max(z_max, q.z());
  }
  // The box's camera-z slab in raw units, one unit wider each side: a point's z is its raw depth
  // times the scale (float rounding of the point ~1e-6 m, inside the box's 1 cm padding).
  const double scale = cameras_[i].depth_scale;
  skip.keep_raw_min =
      static_cast<std::uint16_t>(std::clamp(std::floor(z_min / scale) - 1.0, 0.0, 65535.0));
  skip.keep_raw_max =
      static_cast<std::uint16_t>(std::clamp(std::ceil(z_max / scale) + 1.0, 0.0, 65535.0));
  // Rounded outwards to float.
  skip.keep_x_min = std::nextafter(static_cast<float>(x_min), -INFINITY);
  skip.keep_x_max = std::nextafter(static_cast<float>(x_max), INFINITY);
  skip.keep_y_min = std::nextafter(static_cast<float>(y_min), -INFINITY);
  skip.keep_y_max = std::nextafter(static_cast<float>(y_max), INFINITY);
}

const DepthProjector* CloudFuser::projector(std::size_t i) const {
  return projectors_.at(i) ? &*projectors_[i] : nullptr;
}

void CloudFuser::fuse(const std::vector<cv::Mat>& depth, FusedCloud& out) {
  if (depth.size() != cameras_.size())
    throw std::invalid_argument("CloudFuser::fuse: " + std::to_string(depth.size()) +
                                " depth images for " + std::to_string(cameras_.size()) +
                                " cameras");
  out.clear();
  out.status.resize(cameras_.size(), CameraFrameStatus::kOk);
  // Validate every image first so a bad one leaves no half-fused cloud behind.
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    if (!projectors_[i])
      out.status[i] = CameraFrameStatus::kNoDepth;
    else if (depth[i].empty())
      out.status[i] = CameraFrameStatus::kMissing;
    else
      projectors_[i]->validate(depth[i]);
  }
  const Aabb* crop = filter_.config().crop_world ? &*filter_.config().crop_world : nullptr;
  const bool skipping = ray_skip_ && filter_.voxelGrid() && filter_.voxelGrid()->mask() &&
                        filter_.voxelGrid()->mask()->leaf > 0.0;
  tbb::parallel_for(std::size_t{0}, cameras_.size(), [&](std::size_t i) {
    per_camera_[i].clear();
    counts_[i] = {};
    if (out.status[i] != CameraFrameStatus::kOk) return;
    const RaySkip* skip = nullptr;
    if (skipping) {
      if (skip_built_for_[i] != filter_.voxelGrid()->mask()) buildRaySkip(i, depth[i]);
      keepRays(i);
      skip = &skip_[i];
    }
    counts_[i] = projectors_[i]->appendWorld(depth[i], static_cast<std::uint8_t>(i), crop, skip,
                                             per_camera_[i]);
  });
  std::size_t skipped = 0;
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    out.valid_depth_pixels += counts_[i].valid;
    out.cropped_points += counts_[i].cropped;
    skipped += counts_[i].skipped;
  }
  if (filter_.config().voxel_size > 0.0) {
    filter_.downsample(per_camera_, out.cloud);
    out.masked_points = filter_.maskedPoints() + skipped;
    out.skipped_points = skipped;
    return;
  }
  out.cloud.resize(out.cropped_points);
  std::size_t n = 0;
  for (const PointCloud& c : per_camera_) {
    std::copy(c.xyz.begin(), c.xyz.end(), out.cloud.xyz.begin() + static_cast<std::ptrdiff_t>(n));
    std::copy(c.camera.begin(), c.camera.end(),
              out.cloud.camera.begin() + static_cast<std::ptrdiff_t>(n));
    n += c.size();
  }
}

}  // namespace sepmon::perception
