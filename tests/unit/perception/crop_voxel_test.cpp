// Voxel grid against a brute-force reference and against pcl::VoxelGrid; crop box.
#include "sepmon/perception/crop_voxel.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <random>
#include <tuple>

namespace sepmon::perception {
namespace {

using Key = std::tuple<int, int, int>;

Key keyOf(const Vec3f& p, float inverse_leaf) {
  return {static_cast<int>(std::floor(p.x() * inverse_leaf)),
          static_cast<int>(std::floor(p.y() * inverse_leaf)),
          static_cast<int>(std::floor(p.z() * inverse_leaf))};
}

PointCloud randomCloud(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> x(-2.0f, 3.0f), z(0.0f, 2.0f);
  std::uniform_int_distribution<int> cam(0, 1);
  PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i)
    cloud.push_back(Vec3f(x(rng), x(rng), z(rng)), static_cast<std::uint8_t>(cam(rng)));
  return cloud;
}

// Brute-force centroids per voxel (double sums).
std::map<Key, Vec3> referenceCentroids(const PointCloud& cloud, double leaf) {
  const float inv = 1.0f / static_cast<float>(leaf);
  std::map<Key, std::pair<Vec3, int>> sums;
  for (const Vec3f& p : cloud.xyz) {
    if (!PointCloud::isValid(p)) continue;
    auto& s = sums[keyOf(p, inv)];
    if (s.second == 0) s.first.setZero();
    s.first += p.cast<double>();
    ++s.second;
  }
  std::map<Key, Vec3> out;
  for (const auto& [k, s] : sums) out[k] = s.first / s.second;
  return out;
}

// Centroids are stored as float: 6e-8 relative of coordinates <= 3 m -> < 2e-7 m; PCL also
// sums in float (error ~ n * eps * |p| for n points of a voxel). 1e-5 m bounds both.
constexpr double kCentroidTolerance = 1e-5;

TEST(VoxelGridTest, ReturnsTheCentroidOfEachOccupiedVoxel) {
  PointCloud cloud = randomCloud(200000, 1);
  cloud.push_back(Vec3f::Constant(std::numeric_limits<float>::quiet_NaN()), 0);  // skipped
  const double leaf = 0.05;
  VoxelGrid grid(leaf);
  PointCloud out;
  grid.filter(cloud, out);
  const auto reference = referenceCentroids(cloud, leaf);
  ASSERT_EQ(out.size(), reference.size());
  const float inv = 1.0f / static_cast<float>(leaf);
  std::map<Key, int> seen;
  for (const Vec3f& p : out.xyz) {
    // A centroid lies in its own (convex) voxel, except for float ties at the faces: look in
    // the reference by the key and allow the tolerance.
    const auto it = reference.find(keyOf(p, inv));
    ASSERT_NE(it, reference.end());
    ASSERT_LT((p.cast<double>() - it->second).norm(), kCentroidTolerance);
    ASSERT_EQ(++seen[it->first], 1) << "two output points in one voxel";
  }
}

TEST(VoxelGridTest, AgreesWithPclVoxelGrid) {
  const PointCloud cloud = randomCloud(100000, 2);
  for (double leaf : {0.02, 0.05, 0.1}) {
    VoxelGrid grid(leaf);
    PointCloud ours, theirs;
    grid.filter(cloud, ours);
    voxelGridPclReference(cloud, leaf, theirs);
    ASSERT_EQ(ours.size(), theirs.size()) << "leaf " << leaf;
    const auto reference = referenceCentroids(cloud, leaf);
    const float inv = 1.0f / static_cast<float>(leaf);
    for (const Vec3f& p : theirs.xyz) {
      const auto it = reference.find(keyOf(p, inv));
      ASSERT_NE(it, reference.end());
      ASSERT_LT((p.cast<double>() - it->second).norm(), kCentroidTolerance) << "leaf " << leaf;
    }
  }
}

TEST(VoxelGridTest, KeepsTheMajorityCameraOfAVoxel) {
  PointCloud cloud;
  cloud.push_back(Vec3f(0.01f, 0.01f, 0.01f), 0);
  cloud.push_back(Vec3f(0.02f, 0.01f, 0.01f), 1);
  cloud.push_back(Vec3f(0.03f, 0.01f, 0.01f), 1);
  cloud.push_back(Vec3f(0.04f, 0.01f, 0.01f), 1);
  cloud.push_back(Vec3f(0.51f, 0.01f, 0.01f), 0);  // another voxel
  VoxelGrid grid(0.1);
  PointCloud out;
  grid.filter(cloud, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out.camera[0], 1);
  EXPECT_EQ(out.camera[1], 0);
  EXPECT_NEAR(out.xyz[0].x(), 0.025f, 1e-6f);
}

TEST(VoxelGridTest, ReusesItsWorkspaceAcrossFrames) {
  VoxelGrid grid(0.03);
  PointCloud out;
  for (unsigned seed = 10; seed < 14; ++seed) {
    const PointCloud cloud = randomCloud(20000 + 5000 * seed, seed);
    grid.filter(cloud, out);
    EXPECT_EQ(out.size(), referenceCentroids(cloud, 0.03).size()) << seed;
  }
  PointCloud empty;
  grid.filter(empty, out);
  EXPECT_TRUE(out.empty());
}

TEST(VoxelGridTest, SeveralCloudsGiveTheVoxelsOfTheirConcatenation) {
  // Three "cameras" of overlapping points, in image-like order (runs of neighbours).
  std::vector<PointCloud> clouds(3);
  PointCloud all;
  std::mt19937 rng(21);
  std::normal_distribution<float> noise(0.0f, 0.004f);
  for (std::uint8_t c = 0; c < 3; ++c)
    for (int v = 0; v < 120; ++v)
      for (int u = 0; u < 160; ++u) {
        const Vec3f p(0.005f * u + 0.1f * c + noise(rng), 0.005f * v + noise(rng),
                      1.0f + 0.2f * std::sin(0.05f * u) + noise(rng));
        clouds[c].push_back(p, c);
        all.push_back(p, c);
      }
  clouds[1].push_back(Vec3f::Constant(std::numeric_limits<float>::quiet_NaN()), 1);  // skipped
  for (double leaf : {0.01, 0.03}) {
    VoxelGrid grid(leaf), single(leaf);
    PointCloud split, joined;
    grid.filter(clouds, split);
    single.filter(all, joined);
    ASSERT_EQ(split.size(), joined.size()) << "leaf " << leaf;
    // Same voxels in the same order (first appearance); the centroids differ only by the
    // float rounding of the partial sums (kCentroidTolerance).
    const auto reference = referenceCentroids(all, leaf);
    const float inv = 1.0f / static_cast<float>(leaf);
    std::map<Key, std::array<int, 3>> votes;
    for (std::size_t i = 0; i < all.size(); ++i) ++votes[keyOf(all.xyz[i], inv)][all.camera[i]];
    std::size_t majority_checked = 0;
    for (std::size_t j = 0; j < split.size(); ++j) {
      ASSERT_LT((split.xyz[j] - joined.xyz[j]).norm(), kCentroidTolerance) << leaf << " " << j;
      const auto it = reference.find(keyOf(joined.xyz[j], inv));
      ASSERT_NE(it, reference.end());
      ASSERT_LT((split.xyz[j].cast<double>() - it->second).norm(), kCentroidTolerance);
      // With a strict majority camera in the voxel, both must name it.
      const std::array<int, 3>& n = votes[it->first];
      const int total = n[0] + n[1] + n[2];
      for (int c = 0; c < 3; ++c)
        if (2 * n[c] > total) {
          ASSERT_EQ(split.camera[j], c) << leaf << " " << j;
          ASSERT_EQ(joined.camera[j], c) << leaf << " " << j;
          ++majority_checked;
        }
    }
    EXPECT_GT(majority_checked, split.size() / 2) << "leaf " << leaf;
  }
}

// A mask of the cells c (leaf 0.02 m, a box of 8 cells a side from cell 0).
CellMask maskOf(std::initializer_list<std::array<int, 3>> cells) {
  CellMask m;
  m.leaf = 0.02;
  m.lo = {0, 0, 0};
  m.dims = {8, 8, 8};
  m.bits.assign(m.words(), 0);
  for (const auto& c : cells) m.set(c);
  return m;
}

// Masked cells drop out; every other voxel is what the unmasked grid gives, to the bit, also
// when its points lie on both sides of a masked point in the input order (two runs, whose sums
// float rounding would otherwise tell apart) and whatever the keep box.
TEST(VoxelGridTest, AMaskDropsItsCellsAndLeavesTheOtherVoxelsBitForBit) {
  const CellMask mask = maskOf({{2, 2, 2}, {3, 2, 2}});
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> in_cell(0.0f, 0.0199f);
  auto pointIn = [&](int i, int j, int k) {
    return Vec3f(0.02f * i + in_cell(rng), 0.02f * j + in_cell(rng), 0.02f * k + in_cell(rng));
  };
  VoxelGrid plain(0.02), masked(0.02);
  masked.setMask(&mask);
  PointCloud cloud, a, b;
  for (int trial = 0; trial < 300; ++trial) {
    cloud.clear();
    for (int i = 0; i < 5; ++i) cloud.push_back(pointIn(1, 2, 2), 0);  // V
    cloud.push_back(pointIn(4, 4, 4), 1);                              // W
    cloud.push_back(pointIn(1, 2, 2), 0);                              // V
    cloud.push_back(pointIn(2, 2, 2), 0);                              // masked
    cloud.push_back(pointIn(1, 2, 2), 0);                              // V
    cloud.push_back(pointIn(3, 2, 2), 1);                              // masked
    plain.filter(cloud, a);
    masked.filter(cloud, b);
    ASSERT_EQ(a.size(), 4u);
    ASSERT_EQ(b.size(), 2u);
    EXPECT_EQ(masked.maskedPoints(), 2u);
    ASSERT_EQ(b.xyz[0], a.xyz[0]) << "trial " << trial;  // V
    ASSERT_EQ(b.xyz[1], a.xyz[1]) << "trial " << trial;  // W
    ASSERT_EQ(b.camera[0], 0);
  }
  // A keep box around the masked cells keeps them.
  CellMask kept = mask;
  Aabb box{Vec3(0.045, 0.045, 0.045), Vec3(0.05, 0.05, 0.05)};  // in cell (2, 2, 2)
  kept.keepBox(box);
  EXPECT_FALSE(kept.drops({2, 2, 2}));
  EXPECT_FALSE(kept.drops({3, 2, 2}));  // one cell of margin
  EXPECT_TRUE(mask.drops({2, 2, 2}));
  kept.keepNone();
  EXPECT_TRUE(kept.drops({3, 2, 2}));
  EXPECT_FALSE(kept.drops({9, 2, 2}));  // outside the mask's box
  EXPECT_THROW(VoxelGrid(0.03).setMask(&mask), std::invalid_argument);
}

TEST(VoxelGridTest, RejectsBadLeavesAndFarPoints) {
  EXPECT_THROW(VoxelGrid(0.0), std::invalid_argument);
  EXPECT_THROW(VoxelGrid(-1.0), std::invalid_argument);
  VoxelGrid grid(0.001);  // 2^20 voxels of 1 mm = 1048 m
  PointCloud far, out;
  far.push_back(Vec3f(2000.0f, 0.0f, 0.0f), 0);
  EXPECT_THROW(grid.filter(far, out), std::invalid_argument);
}

TEST(CropBoxTest, KeepsExactlyThePointsInsideAndDropsInvalidOnes) {
  PointCloud cloud = randomCloud(10000, 3);
  cloud.push_back(Vec3f::Constant(std::numeric_limits<float>::quiet_NaN()), 0);
  const Aabb box{Vec3(-1.0, 0.0, 0.5), Vec3(1.0, 2.0, 1.5)};
  PointCloud out;
  cropBox(cloud, box, out);
  std::size_t expected = 0;
  for (const Vec3f& p : cloud.xyz)
    expected +=
        (p.x() >= -1 && p.x() <= 1 && p.y() >= 0 && p.y() <= 2 && p.z() >= 0.5 && p.z() <= 1.5) ? 1
                                                                                                : 0;
  EXPECT_EQ(out.size(), expected);
  for (const Vec3f& p : out.xyz) ASSERT_TRUE(box.contains(p));
  // Volume fraction 2 * 2 * 1 / (5 * 5 * 2) = 8 %.
  EXPECT_NEAR(static_cast<double>(expected) / 10000.0, 0.08, 0.015);
}

TEST(CloudFilterTest, CropsThenDownsamples) {
  FilterConfig config;
  config.crop_world = Aabb{Vec3(0, 0, 0), Vec3(1, 1, 1)};
  config.voxel_size = 0.1;
  CloudFilter filter(config);
  const PointCloud cloud = randomCloud(50000, 4);
  PointCloud out;
  filter.apply(cloud, out);
  PointCloud cropped;
  cropBox(cloud, *config.crop_world, cropped);
  EXPECT_EQ(out.size(), referenceCentroids(cropped, 0.1).size());
  EXPECT_LE(out.size(), 1000u);  // at most 10^3 voxels in the unit cube
  config.voxel_size = -0.1;
  EXPECT_THROW(CloudFilter{config}, std::invalid_argument);
}

}  // namespace
}  // namespace sepmon::perception
