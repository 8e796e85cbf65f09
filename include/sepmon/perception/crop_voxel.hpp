#pragma once
// Crop box and voxel-grid down-sampling of point clouds.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "sepmon/perception/point_cloud.hpp"

namespace sepmon::perception {

/// Points of `in` inside `box` (same frame), as an unorganised cloud; invalid points dropped.
/// `in` and `out` must be different objects.
void cropBox(const PointCloud& in, const Aabb& box, PointCloud& out);

/// The valid points of `in`, unorganised (a copy of `in` when it is unorganised).
void removeInvalid(const PointCloud& in, PointCloud& out);

/// Cells of a voxel grid whose points VoxelGrid drops before down-sampling: cells whose
/// centroid, wherever in the cell it lies, a later stage would remove anyway (background, see
/// BackgroundModel::backgroundCells). Cell k = floor(p · (1 / leaf)) per axis in float, as
/// VoxelGrid computes it. Cells inside the keep box are never dropped.
struct CellMask {
  double leaf = 0.0;  // m; 0 = an empty mask
  std::array<int, 3> lo{0, 0, 0}, dims{0, 0, 0};
  std::vector<std::uint64_t> bits;  // a word per brick of 4 x 4 x 4 cells (see index)
  std::array<int, 3> keep_lo{1, 1, 1}, keep_hi{0, 0, 0};  // inclusive; lo > hi = none

  /// Keep every cell that can hold a point of `box` (world frame).
  void keepBox(const Aabb& box);
  void keepNone() { keep_lo = {1, 1, 1}, keep_hi = {0, 0, 0}; }
  /// True when the cell is masked and not kept.
  bool drops(const std::array<int, 3>& cell) const {
    bool kept = true;
    for (int a = 0; a < 3; ++a) {
      if (cell[a] < lo[a] || cell[a] >= lo[a] + dims[a]) return false;
      kept = kept && cell[a] >= keep_lo[a] && cell[a] <= keep_hi[a];
    }
    return !kept && bit(cell);
  }
  /// True when the cell is masked, whatever the keep box.
  bool masked(const std::array<int, 3>& cell) const {
    for (int a = 0; a < 3; ++a)
      if (cell[a] < lo[a] || cell[a] >= lo[a] + dims[a]) return false;
    return bit(cell);
  }
  /// The keep box's cells as a world box (m), widened by `pad`; nullopt when nothing is kept.
  std::optional<Aabb> keptWorldBox(double pad) const;
  /// Bit index of a cell inside the box: word (its brick; bricks x fastest, then y, then z)
  /// times 64 plus the cell's place in the brick. Neighbouring cells share a word or a cache
  /// line, so the lookups of a surface's points stay in few lines.
  std::size_t index(const std::array<int, 3>& cell) const {
    const auto rel = [&](int a) { return static_cast<std::size_t>(cell[a] - lo[a]); };
    const std::size_t word =
        ((rel(2) >> 2) * bricks(1) + (rel(1) >> 2)) * bricks(0) + (rel(0) >> 2);
    return (word << 6) | ((rel(2) & 3) << 4) | ((rel(1) & 3) << 2) | (rel(0) & 3);
  }
  /// Words of `bits` for the box `dims`.
  std::size_t words() const { return bricks(0) * bricks(1) * bricks(2); }
  void set(const std::array<int, 3>& cell) {
    const std::size_t c = index(cell);
    bits[c >> 6] |= std::uint64_t{1} << (c & 63);
  }
  /// Masked cells (before the keep box).
  std::size_t count() const;

 private:
  std::size_t bricks(int a) const { return (static_cast<std::size_t>(dims[a]) + 3) >> 2; }
  bool bit(const std::array<int, 3>& cell) const {
    const std::size_t c = index(cell);
    return (bits[c >> 6] >> (c & 63)) & 1u;
  }
};

/// Voxel-grid down-sampling: one output point per occupied voxel, the centroid of its points.
/// Voxel (i, j, k) = floor(p * (1 / leaf_size)) per axis, computed in float as pcl::VoxelGrid
/// does, so both assign every point to the same voxel. The output point's camera is the
/// majority camera of the voxel's points (Boyer–Moore vote; with no majority, one of them).
/// Output order: order of first appearance in the input. The workspace (hash tables) grows
/// during warm-up and is then reused without allocation.
class VoxelGrid {
 public:
  /// Throws std::invalid_argument unless leaf_size > 0 (m).
  explicit VoxelGrid(double leaf_size);

  double leafSize() const { return leaf_size_; }
  /// Down-samples `in` (invalid points skipped) into `out` (unorganised). Throws
  /// std::invalid_argument when a point lies beyond +-2^20 voxels of the origin.
  /// `in` and `out` must be different objects.
  void filter(const PointCloud& in, PointCloud& out);
  /// The same over the concatenation of `clouds` (in order), without concatenating them; the
  /// clouds are accumulated in parallel (TBB) and merged in order, so the output is that of
  /// the concatenation up to float rounding of the sums, whatever the thread count.
  void filter(const std::vector<PointCloud>& clouds, PointCloud& out);
  /// Points in the mask's cells are skipped (null: none). The mask must have this grid's leaf
  /// size (std::invalid_argument otherwise) and outlive its use.
  void setMask(const CellMask* mask);
  /// Points skipped by the mask in the last filter().
  std::size_t maskedPoints() const;
  const CellMask* mask() const { return mask_; }
  /// The cell of p, floor(p · (1 / leaf)) per axis in float: the cell the grid puts p in.
  /// Throws std::invalid_argument beyond ±2^20 cells of the origin.
  std::array<int, 3> cellOf(const Vec3f& p) const;
  /// The same without throwing: false beyond ±2^20 cells (or for a non-finite p).
  bool findCell(const Vec3f& p, std::array<int, 3>& cell) const {
    constexpr float kLimit = 1 << 20;
    for (int a = 0; a < 3; ++a) {
      const float f = std::floor(p[a] * inverse_leaf_);
      if (!(f >= -kLimit && f < kLimit)) return false;
      cell[a] = static_cast<int>(f);
    }
    return true;
  }

 private:
  void accumulate(const PointCloud& in);
  void finish(PointCloud& out) const;
  struct Voxel {
    std::uint64_t key;  // packed voxel index
    float sum[3];
    std::uint32_t count;
    std::uint32_t votes;  // Boyer–Moore counter for `camera`
    std::uint8_t camera;
  };
  static void vote(Voxel& v, std::uint8_t cam, std::uint32_t n);
  std::uint32_t voxelId(const std::int64_t index[3], std::uint64_t key);
  void merge(const VoxelGrid& part);
  void reset();
  void growBricks();
  std::uint32_t* findOrInsertBrick(std::uint64_t brick_key);

  // Two levels keep the memory traffic local: a small hash table of bricks (4 x 4 x 4
  // voxels), each brick a block of 64 voxel ids; neighbouring pixels mostly share a brick.
  double leaf_size_;
  float inverse_leaf_;
  std::vector<std::uint64_t> brick_keys_;    // open addressing, linear probing; kEmpty = free
  std::vector<std::uint32_t> brick_ids_;     // brick index per occupied slot
  std::vector<std::uint32_t> brick_slots_;   // slot per brick (to clear the table)
  std::vector<std::uint64_t> brick_key_of_;  // key per brick (to grow the table)
  std::vector<std::uint32_t> blocks_;        // 64 voxel ids per brick (kNoVoxel = none)
  std::vector<Voxel> voxels_;                // in order of first appearance
  std::uint64_t brick_mask_ = 0;
  // Direct-mapped cache of recently used bricks (fits L1): the next image row revisits them.
  static constexpr std::size_t kCacheSize = 1024;
  std::uint64_t cache_keys_[kCacheSize];
  std::uint32_t cache_blocks_[kCacheSize];         // brick index
  std::vector<std::unique_ptr<VoxelGrid>> parts_;  // clouds 1, 2, ... of filter(clouds)
  const CellMask* mask_ = nullptr;
  std::size_t masked_ = 0;
};

/// Reference down-sampling with pcl::VoxelGrid (same leaf): centroids in PCL's order, camera
/// kNoCamera. Slower than VoxelGrid; for tests and benchmarks.
void voxelGridPclReference(const PointCloud& in, double leaf_size, PointCloud& out);

/// Crop box, then voxel grid: the filters applied to a fused cloud.
struct FilterConfig {
  std::optional<Aabb> crop_world;  // keep only points inside (world frame); none = keep all
  double voxel_size = 0.0;         // m; 0 = no down-sampling
};

/// Applies FilterConfig to a cloud; holds the voxel workspace and a scratch cloud.
class CloudFilter {
 public:
  /// Throws std::invalid_argument on a negative voxel size or an inverted crop box.
  explicit CloudFilter(FilterConfig config);
  const FilterConfig& config() const { return config_; }
  /// `in` and `out` must be different objects; out is unorganised.
  void apply(const PointCloud& in, PointCloud& out);
  /// Voxel step only (no-op copy when voxel_size == 0); `in` and `out` must differ.
  void downsample(const PointCloud& in, PointCloud& out);
  /// Voxel step over the concatenation of `clouds`; requires voxel_size > 0.
  void downsample(const std::vector<PointCloud>& clouds, PointCloud& out);
  /// The voxel grid's mask (VoxelGrid::setMask); ignored without a voxel grid.
  void setMask(const CellMask* mask);
  /// Points the mask dropped in the last down-sampling.
  std::size_t maskedPoints() const { return voxel_ ? voxel_->maskedPoints() : 0; }
  /// The voxel grid; nullptr when voxel_size == 0.
  const VoxelGrid* voxelGrid() const { return voxel_ ? &*voxel_ : nullptr; }

 private:
  FilterConfig config_;
  std::optional<VoxelGrid> voxel_;
  PointCloud scratch_;
};

}  // namespace sepmon::perception
