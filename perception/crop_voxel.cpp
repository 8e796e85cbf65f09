#include "sepmon/perception/crop_voxel.hpp"

#include "spatial_hash.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <tbb/parallel_for.h>

namespace sepmon::perception {
namespace {

constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
constexpr int kAxisBits = 21;
constexpr std::int64_t kAxisOffset = std::int64_t{1} << (kAxisBits - 1);  // +-2^20 voxels
constexpr std::size_t kInitialBricks = 1u << 10;
constexpr int kBrickBits = 2;  // 4 voxels a side
constexpr std::int64_t kBrickMask = (1 << kBrickBits) - 1;
constexpr std::size_t kBrickVoxels = 1u << (3 * kBrickBits);
constexpr std::uint32_t kNoVoxel = ~std::uint32_t{0};

std::uint64_t hashKey(std::uint64_t key) { return detail::mix64(key); }

}  // namespace

void cropBox(const PointCloud& in, const Aabb& box, PointCloud& out) {
  assert(&in != &out);
  out.clear();
  out.resize(in.size());
  std::size_t n = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (!box.contains(in.xyz[i])) continue;  // NaN compares false: invalid points drop out
    out.xyz[n] = in.xyz[i];
    out.camera[n] = in.camera[i];
    ++n;
  }
  out.resize(n);
}

void removeInvalid(const PointCloud& in, PointCloud& out) {
  assert(&in != &out);
  out.clear();
  out.resize(in.size());
  std::size_t n = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (!PointCloud::isValid(in.xyz[i])) continue;
    out.xyz[n] = in.xyz[i];
    out.camera[n] = in.camera[i];
    ++n;
  }
  out.resize(n);
}

void CellMask::keepBox(const Aabb& box) {
  const float inverse = 1.0f / static_cast<float>(leaf);
  // Cell indices beyond the grid's +-2^20 are clamped (a far or non-finite box keeps more,
  // never less: NaN keeps everything).
  constexpr float kLimit = 1 << 22;
  const auto cellOf = [&](double x, float if_nan) {
    const float f = std::floor(static_cast<float>(x) * inverse);
    return static_cast<int>(std::isnan(f) ? if_nan : std::clamp(f, -kLimit, kLimit));
  };
  for (int a = 0; a < 3; ++a) {
    // One cell of margin covers float rounding at the box's faces.
    keep_lo[a] = cellOf(box.min[a], -kLimit) - 1;
    keep_hi[a] = cellOf(box.max[a], kLimit) + 1;
  }
}

std::optional<Aabb> CellMask::keptWorldBox(double pad) const {
  for (int a = 0; a < 3; ++a)
    if (keep_lo[a] > keep_hi[a]) return std::nullopt;
  Aabb box;
  for (int a = 0; a < 3; ++a) {
    box.min[a] = keep_lo[a] * leaf - pad;
    box.max[a] = (keep_hi[a] + 1.0) * leaf + pad;
  }
  return box;
}

std::size_t CellMask::count() const {
  std::size_t n = 0;
  for (std::uint64_t w : bits) n += static_cast<std::size_t>(__builtin_popcountll(w));
  return n;
}

VoxelGrid::VoxelGrid(double leaf_size) : leaf_size_(leaf_size) {
  if (!(leaf_size > 0.0) || !std::isfinite(leaf_size))
    throw std::invalid_argument("VoxelGrid: leaf_size must be a positive number, got " +
                                std::to_string(leaf_size));
  // Same float arithmetic as pcl::VoxelGrid (inverse_leaf_size_ = 1.0f / leaf).
  inverse_leaf_ = 1.0f / static_cast<float>(leaf_size);
  brick_keys_.assign(kInitialBricks, kEmpty);
  brick_ids_.resize(kInitialBricks);
  brick_mask_ = kInitialBricks - 1;
}

void VoxelGrid::setMask(const CellMask* mask) {
  if (mask != nullptr && mask->leaf != leaf_size_)
    throw std::invalid_argument("VoxelGrid::setMask: mask leaf " + std::to_string(mask->leaf) +
                                " m, grid leaf " + std::to_string(leaf_size_) + " m");
  mask_ = mask;
}

std::size_t VoxelGrid::maskedPoints() const {
  std::size_t n = masked_;
  for (const auto& part : parts_) n += part->masked_;
  return n;
}

void VoxelGrid::reset() {
  masked_ = 0;
  for (const auto& part : parts_) part->masked_ = 0;
  std::fill(std::begin(cache_keys_), std::end(cache_keys_), kEmpty);
  for (std::uint32_t slot : brick_slots_) brick_keys_[slot] = kEmpty;
  brick_slots_.clear();
  blocks_.clear();
  voxels_.clear();
}

void VoxelGrid::growBricks() {
  const std::size_t capacity = brick_keys_.size() * 2;
  brick_keys_.assign(capacity, kEmpty);
  brick_ids_.assign(capacity, 0);
  brick_mask_ = capacity - 1;
  // Re-insert every brick by its key (brick_key_of_).
  for (std::uint32_t id = 0; id < brick_slots_.size(); ++id) {
    const std::uint64_t key = brick_key_of_[id];
    std::uint64_t slot = hashKey(key) & brick_mask_;
    while (brick_keys_[slot] != kEmpty) slot = (slot + 1) & brick_mask_;
    brick_keys_[slot] = key;
    brick_ids_[slot] = id;
    brick_slots_[id] = static_cast<std::uint32_t>(slot);
  }
}

std::uint32_t* VoxelGrid::findOrInsertBrick(std::uint64_t key) {
  std::uint64_t slot = hashKey(key) & brick_mask_;
  while (true) {
    const std::uint64_t k = brick_keys_[slot];
    if (k == key) return &blocks_[static_cast<std::size_t>(brick_ids_[slot]) * kBrickVoxels];
    if (k == kEmpty) break;
    slot = (slot + 1) & brick_mask_;
  }
  // Load factor <= 1/2 keeps linear probing short.
  if (2 * (brick_slots_.size() + 1) > brick_keys_.size()) {
    growBricks();
    return findOrInsertBrick(key);
  }
  const auto id = static_cast<std::uint32_t>(brick_slots_.size());
  brick_keys_[slot] = key;
  brick_ids_[slot] = id;
  brick_slots_.push_back(static_cast<std::uint32_t>(slot));
  if (brick_key_of_.size() <= id) brick_key_of_.resize(id + 1);
  brick_key_of_[id] = key;
  blocks_.resize(blocks_.size() + kBrickVoxels, kNoVoxel);
  return &blocks_[static_cast<std::size_t>(id) * kBrickVoxels];
}

void VoxelGrid::filter(const PointCloud& in, PointCloud& out) {
  assert(&in != &out);
  reset();
  accumulate(in);
  finish(out);
}

void VoxelGrid::filter(const std::vector<PointCloud>& clouds, PointCloud& out) {
  reset();
  if (clouds.size() == 1) {
    accumulate(clouds.front());
    finish(out);
    return;
  }
  // This grid takes the first cloud, parts_[i - 1] cloud i; merged in order afterwards, so
  // only the later clouds' voxels are inserted twice.
  while (parts_.size() + 1 < clouds.size())
    parts_.push_back(std::make_unique<VoxelGrid>(leaf_size_));
  tbb::parallel_for(std::size_t{0}, clouds.size(), [&](std::size_t i) {
    assert(&clouds[i] != &out);
    if (i == 0) {
      accumulate(clouds[0]);
      return;
    }
    parts_[i - 1]->mask_ = mask_;
    parts_[i - 1]->reset();
    parts_[i - 1]->accumulate(clouds[i]);
  });
  for (std::size_t i = 1; i < clouds.size(); ++i) merge(*parts_[i - 1]);
  finish(out);
}

// Adds the voxels of `part` in its order of first appearance: the ids come out as if this grid
// had accumulated part's points itself, after its own.
void VoxelGrid::merge(const VoxelGrid& part) {
  constexpr std::uint64_t kField = (std::uint64_t{1} << kAxisBits) - 1;
  for (const Voxel& pv : part.voxels_) {
    const std::int64_t index[3] = {static_cast<std::int64_t>(pv.key >> (2 * kAxisBits)),
                                   static_cast<std::int64_t>((pv.key >> kAxisBits) & kField),
                                   static_cast<std::int64_t>(pv.key & kField)};
    Voxel& v = voxels_[voxelId(index, pv.key)];
    for (int a = 0; a < 3; ++a) v.sum[a] += pv.sum[a];
    v.count += pv.count;
    // Votes of a majority candidate merge as that many votes (a majority overall is kept).
    if (pv.votes > 0) vote(v, pv.camera, pv.votes);
  }
}

// Boyer–Moore majority vote, `n` votes for `cam` at once (the same as n single votes).
void VoxelGrid::vote(Voxel& v, std::uint8_t cam, std::uint32_t n) {
  if (v.votes == 0 || v.camera == cam) {
    if (v.votes == 0) v.camera = cam;
    v.votes += n;
  } else if (v.votes >= n) {
    v.votes -= n;
  } else {
    v.votes = n - v.votes;
    v.camera = cam;
  }
}

std::uint32_t VoxelGrid::voxelId(const std::int64_t index[3], std::uint64_t key) {
  const std::uint64_t brick = (static_cast<std::uint64_t>(index[0] >> kBrickBits) << 38) |
                              (static_cast<std::uint64_t>(index[1] >> kBrickBits) << 19) |
                              static_cast<std::uint64_t>(index[2] >> kBrickBits);
  // Blocks are addressed by offset, as blocks_ may grow (and move) on insertion.
  const std::size_t line = (hashKey(brick) >> 40) & (kCacheSize - 1);
  std::size_t block = 0;
  if (cache_keys_[line] == brick) {
    block = static_cast<std::size_t>(cache_blocks_[line]) * kBrickVoxels;
  } else {
    block = static_cast<std::size_t>(findOrInsertBrick(brick) - blocks_.data());
    cache_keys_[line] = brick;
    cache_blocks_[line] = static_cast<std::uint32_t>(block / kBrickVoxels);
  }
  const auto local =
      static_cast<std::size_t>((index[0] & kBrickMask) | ((index[1] & kBrickMask) << kBrickBits) |
                               ((index[2] & kBrickMask) << (2 * kBrickBits)));
  std::uint32_t& id = blocks_[block + local];
  if (id == kNoVoxel) {
    id = static_cast<std::uint32_t>(voxels_.size());
    voxels_.push_back(Voxel{key, {0.0f, 0.0f, 0.0f}, 0, 0, 0});
  }
  return id;
}

std::array<int, 3> VoxelGrid::cellOf(const Vec3f& p) const {
  std::array<int, 3> cell;
  if (!findCell(p, cell))
    throw std::invalid_argument("VoxelGrid: point beyond 2^20 voxels of the origin (leaf " +
                                std::to_string(leaf_size_) + " m)");
  return cell;
}

void VoxelGrid::accumulate(const PointCloud& in) {
  // Consecutive points (image order) mostly fall in one voxel: sum such a run in registers
  // and add it to the voxel when the run ends.
  std::uint64_t run_key = kEmpty;
  std::uint32_t run_id = 0, run_count = 0;
  std::uint8_t run_camera = 0;
  Vec3f run_sum = Vec3f::Zero();
  std::array<int, 3> last_cell{};
  bool last_drops = mask_ != nullptr && mask_->drops(last_cell);
  const auto flush = [&] {
    if (run_count == 0) return;
    Voxel& v = voxels_[run_id];
    v.sum[0] += run_sum.x();
    v.sum[1] += run_sum.y();
    v.sum[2] += run_sum.z();
    v.count += run_count;
    vote(v, run_camera, run_count);
  };
  const auto endRun = [&] {
    flush();
    run_count = 0;
    run_key = kEmpty;
  };
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Vec3f& p = in.xyz[i];
    if (!PointCloud::isValid(p)) {
      if (in.camera[i] == kMaskedMarker) endRun();  // masked points were here
      continue;
    }
    const std::array<int, 3> cell = cellOf(p);
    if (cell != last_cell) {  // consecutive points mostly share a cell: look its bit up once
      last_cell = cell;
      last_drops = mask_ != nullptr && mask_->drops(cell);
    }
    if (last_drops) {
      // Close the run: a kept voxel's points on either side of a masked one are summed as
      // two runs, as without the mask (float sums are not associative).
      endRun();
      ++masked_;
      continue;
    }
    const std::int64_t index[3] = {cell[0] + kAxisOffset, cell[1] + kAxisOffset,
                                   cell[2] + kAxisOffset};
    const std::uint64_t key = (static_cast<std::uint64_t>(index[0]) << (2 * kAxisBits)) |
                              (static_cast<std::uint64_t>(index[1]) << kAxisBits) |
                              static_cast<std::uint64_t>(index[2]);
    const std::uint8_t cam = in.camera[i];
    if (key == run_key && cam == run_camera) {
      run_sum += p;
      ++run_count;
      continue;
    }
    flush();
    run_id = voxelId(index, key);
    run_key = key;
    run_camera = cam;
    run_sum = p;
    run_count = 1;
  }
  flush();
}

void VoxelGrid::finish(PointCloud& out) const {
  out.clear();
  out.resize(voxels_.size());
  for (std::size_t j = 0; j < voxels_.size(); ++j) {
    const Voxel& v = voxels_[j];
    const float inv = 1.0f / static_cast<float>(v.count);
    out.xyz[j] = Vec3f(v.sum[0] * inv, v.sum[1] * inv, v.sum[2] * inv);
    out.camera[j] = v.camera;
  }
}

void voxelGridPclReference(const PointCloud& in, double leaf_size, PointCloud& out) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr source(new pcl::PointCloud<pcl::PointXYZ>);
  source->reserve(in.size());
  for (const Vec3f& p : in.xyz)
    if (PointCloud::isValid(p)) source->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::PointCloud<pcl::PointXYZ> filtered;
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(source);
  const auto leaf = static_cast<float>(leaf_size);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.filter(filtered);
  out.clear();
  out.reserve(filtered.size());
  for (const pcl::PointXYZ& p : filtered) out.push_back(Vec3f(p.x, p.y, p.z), kNoCamera);
}

CloudFilter::CloudFilter(FilterConfig config) : config_(std::move(config)) {
  if (!(config_.voxel_size >= 0.0) || !std::isfinite(config_.voxel_size))
    throw std::invalid_argument("CloudFilter: voxel_size must be >= 0, got " +
                                std::to_string(config_.voxel_size));
  if (config_.crop_world && !config_.crop_world->isValid())
    throw std::invalid_argument("CloudFilter: crop box has min > max");
  if (config_.voxel_size > 0.0) voxel_.emplace(config_.voxel_size);
}

void CloudFilter::downsample(const PointCloud& in, PointCloud& out) {
  if (voxel_)
    voxel_->filter(in, out);
  else
    removeInvalid(in, out);
}

void CloudFilter::downsample(const std::vector<PointCloud>& clouds, PointCloud& out) {
  if (!voxel_) throw std::logic_error("CloudFilter::downsample: voxel_size is 0");
  voxel_->filter(clouds, out);
}

void CloudFilter::setMask(const CellMask* mask) {
  if (voxel_) voxel_->setMask(mask);
}

void CloudFilter::apply(const PointCloud& in, PointCloud& out) {
  if (!config_.crop_world) {
    downsample(in, out);
    return;
  }
  if (!voxel_) {
    cropBox(in, *config_.crop_world, out);
    return;
  }
  cropBox(in, *config_.crop_world, scratch_);
  voxel_->filter(scratch_, out);
}

}  // namespace sepmon::perception
