#include "sepmon/perception/pcd_reader.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <stdexcept>

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "pcd_layout.hpp"
#include "sepmon/common/error.hpp"

namespace sepmon::perception {
namespace fs = std::filesystem;
namespace {

/// "000042.pcd" -> 42; -1 for any other name.
long frameNumber(const fs::path& file) {
  if (file.extension() != ".pcd") return -1;
  const std::string stem = file.stem().string();
  if (stem.size() < 6 || stem.size() > 12) return -1;
  if (!std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stol(stem);
}

void collectFrames(const fs::path& dir, std::set<long>& frames) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const long f = frameNumber(it->path());
    if (f >= 0) frames.insert(f);
  }
}

std::string frameFile(long frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%06ld.pcd", frame);
  return name;
}

}  // namespace

PcdHeader readPcdHeader(const std::string& path) { return pcd::readLayout(path).header; }

void readPcd(const std::string& path, PointCloud& out, std::uint8_t camera_index) {
  const pcd::Layout layout = pcd::readLayout(path);
  pcd::readBody(path, layout, out, camera_index);
}

void readPcdPclReference(const std::string& path, PointCloud& out, std::uint8_t camera_index) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  if (pcl::io::loadPCDFile(path, cloud) < 0) throw InputError("PCL cannot read the file", path);
  out.clear();
  for (const pcl::PointXYZ& p : cloud.points) {
    const Vec3f v(p.x, p.y, p.z);
    if (cloud.height > 1 || v.allFinite()) out.push_back(v, camera_index);
  }
  if (cloud.height > 1) {
    out.width = static_cast<int>(cloud.width);
    out.height = static_cast<int>(cloud.height);
  }
}

PointCloud readPcd(const std::string& path, std::uint8_t camera_index) {
  PointCloud cloud;
  readPcd(path, cloud, camera_index);
  return cloud;
}

void writePcd(const std::string& path, const PointCloud& cloud, PcdFormat format) {
  pcl::PointCloud<pcl::PointXYZ> out;
  out.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    out[i] = pcl::PointXYZ(cloud.xyz[i].x(), cloud.xyz[i].y(), cloud.xyz[i].z());
  if (cloud.isOrganised()) {
    out.width = static_cast<std::uint32_t>(cloud.width);
    out.height = static_cast<std::uint32_t>(cloud.height);
    out.is_dense = false;
  } else {
    out.width = static_cast<std::uint32_t>(cloud.size());
    out.height = 1;
    out.is_dense = true;
  }
  int rc = -1;
  switch (format) {
    case PcdFormat::kAscii:
      rc = pcl::io::savePCDFileASCII(path, out);
      break;
    case PcdFormat::kBinary:
      rc = pcl::io::savePCDFileBinary(path, out);
      break;
    case PcdFormat::kBinaryCompressed:
      rc = pcl::io::savePCDFileBinaryCompressed(path, out);
      break;
  }
  if (rc < 0) throw std::runtime_error(path + ": cannot write the PCD file");
}

PcdSequence::PcdSequence(const std::string& root, const std::vector<Camera>& cameras)
    : root_(root), cameras_(cameras) {
  const fs::path clouds = fs::path(root) / "clouds";
  if (!fs::is_directory(clouds))
    throw InputError("no clouds/ folder in the PCD sequence", root, -1, "clouds");
  std::set<long> frames;
  for (const Camera& c : cameras_)
    if (c.has_depth && !c.name.empty() && fs::is_directory(clouds / c.name)) per_camera_ = true;
  if (per_camera_) {
    for (const Camera& c : cameras_)
      if (c.has_depth) collectFrames(clouds / c.name, frames);
  } else {
    collectFrames(clouds, frames);
  }
  frames_.assign(frames.begin(), frames.end());
  if (frames_.empty())
    throw InputError(
        "no <frame:06d>.pcd file in clouds/" + std::string(per_camera_ ? "<camera>/" : ""), root,
        -1, "clouds");
}

std::string PcdSequence::path(long frame, std::size_t camera) const {
  fs::path p = fs::path(root_) / "clouds";
  if (per_camera_) p /= cameras_.at(camera).name;
  return (p / frameFile(frame)).string();
}

void PcdSequence::readCamera(long frame, std::size_t camera, PointCloud& out) const {
  if (!per_camera_) throw std::logic_error("PcdSequence::readCamera: fused layout");
  if (camera >= cameras_.size() || camera >= kNoCamera)
    throw std::invalid_argument("PcdSequence::readCamera: no camera " + std::to_string(camera));
  const std::string file = path(frame, camera);
  if (!fs::exists(file)) throw InputError("missing PCD file", file, frame);
  readPcd(file, out, static_cast<std::uint8_t>(camera));
}

void PcdSequence::read(long frame, FusedCloud& out) {
  out.clear();
  if (!per_camera_) {
    const std::string file = path(frame);
    if (!fs::exists(file)) {
      out.status.push_back(CameraFrameStatus::kMissing);
      return;
    }
    readPcd(file, out.cloud, kNoCamera);
    out.status.push_back(CameraFrameStatus::kOk);
    out.valid_depth_pixels = out.cropped_points = out.cloud.size();
    return;
  }
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    if (!cameras_[c].has_depth) {
      out.status.push_back(CameraFrameStatus::kNoDepth);
      continue;
    }
    const std::string file = path(frame, c);
    if (!fs::exists(file)) {
      out.status.push_back(CameraFrameStatus::kMissing);
      continue;
    }
    readPcd(file, scratch_, static_cast<std::uint8_t>(c));
    out.status.push_back(CameraFrameStatus::kOk);
    const Eigen::Isometry3f T = cameras_[c].T_world_camera.cast<float>();
    for (std::size_t i = 0; i < scratch_.size(); ++i)
      if (PointCloud::isValid(scratch_.xyz[i]))
        out.cloud.push_back(T * scratch_.xyz[i], scratch_.camera[i]);
  }
  out.valid_depth_pixels = out.cropped_points = out.cloud.size();
}

}  // namespace sepmon::perception
