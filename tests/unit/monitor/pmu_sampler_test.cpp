// The PMU's batched normals: bit for bit against the scalar reference of the same generator
// (pmu::slotNormal, built on Random123's Philox4x32), and their distribution.
#include "sepmon/monitor/pmu_sampler.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

#include "sepmon/uncertainty/random_stream.hpp"
#include "sepmon/uncertainty/special_functions.hpp"

namespace sepmon::monitor::pmu {
namespace {

constexpr double kR = uncertainty::detail::NormalZiggurat<256>::kTailStart;

TEST(PmuSamplerTest, BatchedDrawsAreBitIdenticalToTheScalarReference) {
  constexpr int kCount = 200;  // not a multiple of the SIMD width or the lane pad
  std::vector<double> out(8 * kCount);
  std::vector<std::uint64_t> words(static_cast<std::size_t>(slotWordsSize(8, kCount)));
  long compared = 0;
  long tail = 0;  // |z| > r: only the scalar path (the normal's redraw counters) makes these
  // Trial offsets: from 0, and across N = 2^32 (lo32(N) wraps inside the block); a seed and a
  // stream wider than 32 bits.
  const std::uint64_t starts[] = {0, (std::uint64_t{1} << 24) - 100};
  for (std::uint64_t start : starts) {
    for (int n : {1, 3, 6, 7}) {
      for (int slot : {0, 17, kJointSlot}) {
        for (std::uint64_t t0 = start; t0 < start + 20000; t0 += kCount) {
          const std::uint64_t seed = 42 + (std::uint64_t{7} << 40);
          const std::uint64_t stream = 9 + (std::uint64_t{3} << 35);
          drawSlotNormals(seed, stream, slot, n, t0, kCount, out.data(), kCount, words.data());
          for (int i = 0; i < kCount; ++i) {
            for (int j = 0; j < n; ++j) {
              const double expected = slotNormal(seed, stream, t0 + i, slot, j);
              ASSERT_EQ(out[j * kCount + i], expected)
                  << "n " << n << " slot " << slot << " trial " << t0 + i << " draw " << j;
              ++compared;
              tail += std::fabs(expected) > kR;
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(compared, 2L * 12 * 100 * 200 * (1 + 3 + 6 + 7) / 4);
  // P(|z| > r) = 2.58e-4: ≈ 526 of the 2.04e6 draws (Poisson SD 23) came from the tail path.
  EXPECT_GT(tail, 400);
}

TEST(PmuSamplerTest, CountersOfDifferentTrialsAndSlotsAreDistinct) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t t = 0; t < 50; ++t)
    for (int slot = 0; slot < kSlotsPerTrial; ++slot) seen.insert(slotCounter(t, slot));
  EXPECT_EQ(seen.size(), 50u * kSlotsPerTrial);
  // Different slots, trials, seeds and streams give different normals.
  const double base = slotNormal(1, 2, 3, 4, 0);
  EXPECT_NE(base, slotNormal(1, 2, 3, 5, 0));
  EXPECT_NE(base, slotNormal(1, 2, 4, 4, 0));
  EXPECT_NE(base, slotNormal(1, 3, 3, 4, 0));
  EXPECT_NE(base, slotNormal(2, 2, 3, 4, 0));
  EXPECT_NE(base, slotNormal(1, 2, 3, 4, 1));
}

// 10^6 batched normals (7 per trial: all three positions of a call, three calls) against
// N(0, 1). Every threshold is 5 standard errors of the statistic (a false alarm ≈ 6e-7 each),
// or the KS α = 1e-6 quantile.
TEST(PmuSamplerTest, BatchedNormalsFollowTheStandardNormalDistribution) {
  constexpr int kN = 7;
  constexpr int kBlock = 256;
  constexpr long kTrials = 142858;  // 7 · 142858 ≈ 10^6 normals
  constexpr double kSigmas = 5.0;
  std::vector<double> out(kN * kBlock);
  std::vector<std::uint64_t> words(static_cast<std::size_t>(slotWordsSize(kN, kBlock)));
  std::vector<double> z;
  z.reserve(kN * kTrials);
  double cross_same_call = 0.0, cross_next_call = 0.0;  // Σ z0·z1 and Σ z2·z3 per trial
  for (long t0 = 0; t0 < kTrials; t0 += kBlock) {
    const int count = static_cast<int>(std::min<long>(kBlock, kTrials - t0));
    drawSlotNormals(5, 11, 3, kN, static_cast<std::uint64_t>(t0), count, out.data(), kBlock,
                    words.data());
    for (int i = 0; i < count; ++i) {
      for (int j = 0; j < kN; ++j) z.push_back(out[j * kBlock + i]);
      cross_same_call += out[i] * out[kBlock + i];
      cross_next_call += out[2 * kBlock + i] * out[3 * kBlock + i];
    }
  }
  const double m = static_cast<double>(z.size());
  double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0, largest = 0.0;
  long beyond_r = 0, beyond_4 = 0;
  for (double v : z) {
    s1 += v;
    s2 += v * v;
    s3 += v * v * v;
    s4 += v * v * v * v;
    largest = std::max(largest, std::fabs(v));
    beyond_r += std::fabs(v) > kR;
    beyond_4 += std::fabs(v) > 4.0;
  }
  // Raw moments of N(0, 1): E z = 0 (SE 1/√M), E z² = 1 (Var z² = 2), E z³ = 0 (Var z³ = 15),
  // E z⁴ = 3 (Var z⁴ = 105 − 9 = 96).
  EXPECT_NEAR(s1 / m, 0.0, kSigmas / std::sqrt(m));
  EXPECT_NEAR(s2 / m, 1.0, kSigmas * std::sqrt(2.0 / m));
  EXPECT_NEAR(s3 / m, 0.0, kSigmas * std::sqrt(15.0 / m));
  EXPECT_NEAR(s4 / m, 3.0, kSigmas * std::sqrt(96.0 / m));
  // Independence within a call (positions 0, 1) and across calls (2, 3): E z_a z_b = 0, SE 1/√T.
  const double trials = static_cast<double>(kTrials);
  EXPECT_NEAR(cross_same_call / trials, 0.0, kSigmas / std::sqrt(trials));
  EXPECT_NEAR(cross_next_call / trials, 0.0, kSigmas / std::sqrt(trials));
  // The tail path: counts beyond r and beyond 4 are binomial (SE √(M p (1 − p))).
  for (const auto& [limit, count] : {std::pair<double, long>{kR, beyond_r}, {4.0, beyond_4}}) {
    const double p = 2.0 * uncertainty::normalCdf(-limit);
    EXPECT_NEAR(static_cast<double>(count), m * p, kSigmas * std::sqrt(m * p * (1.0 - p)))
        << "beyond " << limit;
  }
  EXPECT_LT(largest, normalDrawBound());
  // Kolmogorov–Smirnov: P(√M·D > x) ≈ 2·exp(−2x²), so x = 2.69 at α = 1e-6.
  std::sort(z.begin(), z.end());
  double d = 0.0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    const double f = uncertainty::normalCdf(z[i]);
    d = std::max({d, f - static_cast<double>(i) / m, static_cast<double>(i + 1) / m - f});
  }
  EXPECT_LT(std::sqrt(m) * d, 2.69);
  // χ² over 1000 equiprobable cells (df 999: mean 999, SD √1998 = 44.7), i.e. < 999 + 5·44.7.
  constexpr int kCells = 1000;
  std::vector<long> cells(kCells, 0);
  for (double v : z)
    ++cells[std::min(kCells - 1, static_cast<int>(uncertainty::normalCdf(v) * kCells))];
  const double expected = m / kCells;
  double chi2 = 0.0;
  for (long c : cells) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 999.0 + kSigmas * std::sqrt(2.0 * 999.0));
  EXPECT_GT(chi2, 999.0 - kSigmas * std::sqrt(2.0 * 999.0));  // not suspiciously uniform
}

TEST(PmuSamplerTest, DrawBoundFollowsFromTheZigguratTail) {
  EXPECT_NEAR(normalDrawBound(), kR + 54.0 * std::log(2.0) / kR, 1e-9);
  EXPECT_NEAR(normalDrawBound(), 13.897, 1e-3);
}

}  // namespace
}  // namespace sepmon::monitor::pmu
