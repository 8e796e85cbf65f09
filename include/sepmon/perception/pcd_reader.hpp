#pragma once
// PCD files (ASCII, binary, binary_compressed; organised or not) and PCD sequences
// root/clouds/<frame:06d>.pcd (fused, world frame) or root/clouds/<camera>/<frame:06d>.pcd
// (per camera, camera frame). sepmon parses the files itself (pcd_layout.cpp): PCL 1.13's
// reader crashed or over-allocated on malformed files while fuzzing; PCL writes them.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sepmon/perception/camera.hpp"
#include "sepmon/perception/cloud_fusion.hpp"
#include "sepmon/perception/point_cloud.hpp"

namespace sepmon::perception {

enum class PcdFormat { kAscii, kBinary, kBinaryCompressed };

/// The header fields of a PCD file.
struct PcdHeader {
  std::string version;
  std::vector<std::string> fields;
  long width = 0, height = 0, points = 0;
  std::string data;  // "ascii", "binary" or "binary_compressed"
};
/// Throws sepmon::InputError naming the file and field on a missing file or a bad header.
PcdHeader readPcdHeader(const std::string& path);

/// Reads the x, y, z fields (float or double) of a PCD file, tagging every point
/// `camera_index`. Unorganised files (HEIGHT 1): non-finite points are dropped. Organised
/// files: the layout is kept and non-finite points are NaN. Throws sepmon::InputError naming
/// the file on a missing, truncated or corrupt file, or one without x, y, z.
void readPcd(const std::string& path, PointCloud& out, std::uint8_t camera_index = kNoCamera);
PointCloud readPcd(const std::string& path, std::uint8_t camera_index = kNoCamera);
/// The same points as PCL's pcl::io::loadPCDFile reads them (x, y, z as PointXYZ); for tests
/// that check sepmon's own reader against PCL on well-formed files. Throws InputError when PCL
/// cannot read the file.
void readPcdPclReference(const std::string& path, PointCloud& out,
                         std::uint8_t camera_index = kNoCamera);

/// Writes x, y, z (float) with the cloud's organisation. Throws std::runtime_error on failure.
void writePcd(const std::string& path, const PointCloud& cloud, PcdFormat format);

class PcdSequence {
 public:
  /// Opens root/clouds/: per-camera layout when a folder clouds/<name> exists for one of the
  /// depth `cameras` (then those clouds are in the camera frame and T_world_camera places
  /// them), else the fused layout (world frame). Throws sepmon::InputError when root/clouds
  /// holds no frame.
  explicit PcdSequence(const std::string& root, const std::vector<Camera>& cameras = {});

  bool isPerCamera() const { return per_camera_; }
  /// Frame numbers with at least one file, ascending.
  const std::vector<long>& frames() const { return frames_; }
  /// The file of `frame` (fused layout: `camera` ignored).
  std::string path(long frame, std::size_t camera = 0) const;

  /// Fused layout: the file's cloud as stored (organised stays organised), status {kOk} or
  /// {kMissing}. Per camera: every camera's cloud in the world frame, unorganised, tagged with
  /// the camera index; a missing file makes that camera kMissing. Throws sepmon::InputError
  /// naming the file on a bad file.
  void read(long frame, FusedCloud& out);
  /// Per-camera layout: camera i's cloud in its own frame, as stored. Throws InputError when
  /// the file is missing or bad, std::logic_error in the fused layout.
  void readCamera(long frame, std::size_t camera, PointCloud& out) const;

 private:
  std::string root_;
  std::vector<Camera> cameras_;
  bool per_camera_ = false;
  std::vector<long> frames_;
  PointCloud scratch_;
};

}  // namespace sepmon::perception
