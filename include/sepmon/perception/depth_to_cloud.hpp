#pragma once
// Depth image (16-bit, z along the optical axis) to 3D points. The per-pixel ray table is the
// model (built once per camera, distortion inverted there); projection allocates nothing.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sepmon/perception/camera.hpp"
#include "sepmon/perception/point_cloud.hpp"

namespace sepmon::perception {

/// Throws sepmon::InputError (field named) when the camera's intrinsics, depth scale or noise
/// ranges are unusable.
void validateCamera(const Camera& camera);

class VoxelGrid;
struct CellMask;

/// Pixels whose points are known, before projecting them, to fall in masked voxel cells
/// (CloudFuser's ray skip): per pixel a raw depth interval [lo, hi] (lo > hi: none), and a
/// rectangle in ray space (x/z, y/z) and a range of raw depths (the box's camera-z slab),
/// where a point can reach the mask's keep box. A pixel in its interval is skipped unprojected,
/// but where its ray and depth are in both: there it is projected, and skipped when `grid`
/// puts its point in a cell `mask` drops (outside the keep box). A skipped pixel leaves one
/// VoxelGrid::kMaskedMarker point in the output in place of its run of masked points.
struct RaySkip {
  std::vector<std::uint16_t> lo, hi;  // row-major, width * height; empty = no skipping
  // Per pixel the raw depths whose points may lie in the crop box (DepthProjector::cropRange):
  // a pixel outside is left out by the crop, unprojected. Same layout.
  std::vector<std::uint16_t> crop_lo, crop_hi;
  bool all_rays = false;  // skip wherever the interval allows (nothing kept)
  float keep_x_min = 0.0f, keep_x_max = 0.0f, keep_y_min = 0.0f, keep_y_max = 0.0f;
  // Raw depths at which a point can reach the keep box (its camera-z slab, rounded outwards):
  // a pixel in its interval with a raw depth outside is skipped wherever its ray points.
  std::uint16_t keep_raw_min = 0, keep_raw_max = 65535;
  const VoxelGrid* grid = nullptr;  // the grid and mask the intervals were checked against
  const CellMask* mask = nullptr;
};

/// A crop box in float, tested as appendWorld tests its points (null box: everything).
struct FloatCrop {
  explicit FloatCrop(const Aabb* box);
  bool contains(const Vec3f& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
  Vec3f lo, hi;
};

/// What appendWorld did with one image.
struct AppendCounts {
  std::size_t valid = 0;    // valid depth pixels (before the crop)
  std::size_t cropped = 0;  // of those inside the crop box (appended or skipped)
  std::size_t skipped = 0;  // of those skipped by the RaySkip (inside masked cells)
};

class DepthProjector {
 public:
  /// Validates the camera and builds the ray table (one normalised ray per pixel, the
  /// distortion inverted by pixelToNormalized). A pixel whose inversion does not converge, or
  /// lands beyond a fold of the distortion model (Jacobian determinant <= 0, or a radial
  /// profile that stops rising before the ray), gets a NaN ray and is always invalid.
  explicit DepthProjector(const Camera& camera);

  const Camera& camera() const { return camera_; }
  /// Ray (x/z, y/z) of pixel (u, v) in the camera frame; NaN when distortion cannot be inverted.
  const Eigen::Vector2f& ray(int u, int v) const {
    return rays_[static_cast<std::size_t>(v) * camera_.intrinsics.width + u];
  }
  /// Throws sepmon::InputError naming the camera unless depth is CV_16UC1 of the camera's size.
  void validate(const cv::Mat& depth) const;

  /// Camera-frame points. organised: width x height cloud, invalid pixels NaN; otherwise only
  /// the valid pixels. Invalid: depth 0, outside [noise.min_range, noise.max_range], or a ray
  /// that cannot be undistorted. Every point is tagged `camera_index`.
  void toCameraCloud(const cv::Mat& depth, std::uint8_t camera_index, bool organised,
                     PointCloud& out) const;

  /// Appends the valid pixels, transformed by T_world_camera, to `out` (unorganised), keeping
  /// only those inside `crop_world` when given. Returns the number of valid depth pixels
  /// (before the crop).
  std::size_t appendWorld(const cv::Mat& depth, std::uint8_t camera_index, const Aabb* crop_world,
                          PointCloud& out) const;
  /// The same, leaving out the pixels `skip` marks (see RaySkip), with the counts.
  AppendCounts appendWorld(const cv::Mat& depth, std::uint8_t camera_index, const Aabb* crop_world,
                           const RaySkip* skip, PointCloud& out) const;

  /// Raw depths [lo, hi] outside which the point of `pixel` is surely outside `crop`: the
  /// ray's slab through the box widened by 1 mm (the float point is within ~1e-5 m of the
  /// exact one), rounded outwards. lo > hi: no depth is inside; [0, 65535] for a NaN ray.
  void cropRange(std::size_t pixel, const FloatCrop& crop, std::uint16_t& lo,
                 std::uint16_t& hi) const;
  /// Valid raw depth range.
  std::uint16_t minRaw() const { return min_raw_; }
  std::uint16_t maxRaw() const { return max_raw_; }
  /// The world point of pixel `pixel` (row-major index) at raw depth `raw`, computed exactly as
  /// appendWorld computes it (float, fixed operation order).
  Vec3f worldPoint(std::size_t pixel, std::uint16_t raw) const {
    const Eigen::Vector2f& r = rays_[pixel];
    const float z = static_cast<float>(raw) * scale_;
    const float x = r.x() * z, y = r.y() * z;
    return {R_(0, 0) * x + R_(0, 1) * y + R_(0, 2) * z + t_.x(),
            R_(1, 0) * x + R_(1, 1) * y + R_(1, 2) * z + t_.y(),
            R_(2, 0) * x + R_(2, 1) * y + R_(2, 2) * z + t_.z()};
  }

 private:
  // appendWorld's tiles: kTile pixels of a row, with the bounding box of their finite rays
  // (min > max: none), to skip a tile whose rays all miss the keep box without projecting it.
  static constexpr int kTile = 16;
  struct TileRays {
    float x_min, x_max, y_min, y_max;
  };
  int tilesPerRow() const { return (camera_.intrinsics.width + kTile - 1) / kTile; }

  Camera camera_;
  std::vector<Eigen::Vector2f> rays_;  // row-major, width * height
  std::vector<TileRays> tile_rays_;    // row-major, tilesPerRow() * height
  std::uint16_t min_raw_ = 1;          // valid raw depth range [min_raw_, max_raw_]
  std::uint16_t max_raw_ = 65535;
  float scale_ = 0.0f;  // depth_scale in float
  Eigen::Matrix3f R_;   // T_world_camera in float
  Vec3f t_;
};

}  // namespace sepmon::perception
