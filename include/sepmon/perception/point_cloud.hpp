#pragma once
// sepmon's light point cloud: float xyz plus the index of the camera each point came from.
// PCL types stay inside perception's .cpp files; this header is cheap to include.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sepmon/common/types.hpp"

namespace sepmon::perception {

using Vec3f = Eigen::Vector3f;

/// Camera index of a point whose source camera is unknown (e.g. a fused PCD file).
inline constexpr std::uint8_t kNoCamera = 255;
/// Camera tag of a marker point (coordinates NaN) standing for points left out upstream because
/// they lie in a voxel grid's masked cells (CloudFuser's ray skip): VoxelGrid ends its current
/// run of points there, as such a point would, and otherwise ignores it.
inline constexpr std::uint8_t kMaskedMarker = 254;

/// A point cloud in the frame its owner names (world for fused clouds).
/// Unorganised (width == height == 0): every point is finite.
/// Organised (height > 0): width * height points in row-major image order; invalid pixels are
/// NaN (test with isValid()).
struct PointCloud {
  std::vector<Vec3f> xyz;            // m
  std::vector<std::uint8_t> camera;  // source camera index per point (kNoCamera: unknown)
  int width = 0;                     // organised: image columns; unorganised: 0
  int height = 0;                    // organised: image rows; unorganised: 0

  std::size_t size() const { return xyz.size(); }
  bool empty() const { return xyz.empty(); }
  bool isOrganised() const { return height > 0; }
  /// Removes the points and the organisation; keeps the capacity (no reallocation later).
  void clear() {
    xyz.clear();
    camera.clear();
    width = height = 0;
  }
  void reserve(std::size_t n) {
    xyz.reserve(n);
    camera.reserve(n);
  }
  void push_back(const Vec3f& p, std::uint8_t camera_index) {
    xyz.push_back(p);
    camera.push_back(camera_index);
  }
  /// Resizes both arrays (new points uninitialised); for writers that fill by index.
  void resize(std::size_t n) {
    xyz.resize(n);
    camera.resize(n);
  }
  static bool isValid(const Vec3f& p) { return std::isfinite(p.x()); }
};

/// Axis-aligned box [min, max] (m), e.g. the cell's crop box in the world frame.
struct Aabb {
  Vec3 min = Vec3::Zero();
  Vec3 max = Vec3::Zero();
  bool contains(const Vec3f& p) const {
    return p.x() >= min.x() && p.x() <= max.x() && p.y() >= min.y() && p.y() <= max.y() &&
           p.z() >= min.z() && p.z() <= max.z();
  }
  bool isValid() const { return (min.array() <= max.array()).all(); }
};

}  // namespace sepmon::perception
