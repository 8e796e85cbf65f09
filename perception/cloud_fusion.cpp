#include "sepmon/perception/cloud_fusion.hpp"

#include <algorithm>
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
  std::vector<std::size_t>& valid = valid_pixels_;
  valid.assign(cameras_.size(), 0);
  tbb::parallel_for(std::size_t{0}, cameras_.size(), [&](std::size_t i) {
    per_camera_[i].clear();
    if (out.status[i] != CameraFrameStatus::kOk) return;
    valid[i] =
        projectors_[i]->appendWorld(depth[i], static_cast<std::uint8_t>(i), crop, per_camera_[i]);
  });
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    out.valid_depth_pixels += valid[i];
    out.cropped_points += per_camera_[i].size();
  }
  if (filter_.config().voxel_size > 0.0) {
    filter_.downsample(per_camera_, out.cloud);
    out.masked_points = filter_.maskedPoints();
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
