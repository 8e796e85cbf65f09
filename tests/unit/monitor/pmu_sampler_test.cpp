// The PMU's batched normals: bit for bit against the scalar reference of the same generator
// (pmu::slotNormal, built on Random123's Philox4x32), the float32 quantile against a double
// one, its largest value over every word, and the distribution of the draws.
#include "sepmon/monitor/pmu_sampler.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

#include "sepmon/uncertainty/special_functions.hpp"

namespace sepmon::monitor::pmu {
namespace {

// Beyond |z| ≈ 3.08 (w ≥ 5.5) the quantile uses its tail polynomial.
constexpr double kTailPolynomial = 3.1;

TEST(PmuSamplerTest, BatchedDrawsAreBitIdenticalToTheScalarReference) {
  constexpr int kCount = 200;  // not a multiple of the SIMD width or the lane pad
  std::vector<double> out(9 * kCount);
  std::vector<std::uint64_t> words(static_cast<std::size_t>(slotWordsSize(9, kCount)));
  long compared = 0;
  long tail = 0;  // draws from the tail polynomial
  // Trial offsets: from 0, and across N = 2^32 (lo32(N) wraps inside the block); a seed and a
  // stream wider than 32 bits.
  const std::uint64_t starts[] = {0, (std::uint64_t{1} << 24) - 100};
  for (std::uint64_t start : starts) {
    for (int n : {1, 3, 4, 6, 9}) {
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
              tail += std::fabs(expected) > kTailPolynomial;
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(compared, 2L * 3 * 100 * 200 * (1 + 3 + 4 + 6 + 9));
  // P(|z| > 3.1) = 1.94e-3: ≈ 5350 of the 2.76e6 draws (Poisson SD 73).
  EXPECT_GT(tail, 4500);
}

// The vectorised loop against the scalar function on the words where the arithmetic is most
// delicate: both ends (the tail, v down to 2⁻³³), the centre (x down to 2⁻³²), and a stride
// through the rest.
TEST(PmuSamplerTest, VectorisedQuantileIsBitIdenticalToTheScalarOne) {
  std::vector<std::uint64_t> words;
  for (std::uint64_t k = 0; k < 70000; ++k) {
    words.push_back(k);
    words.push_back(0xffffffffu - k);
    words.push_back(0x80000000u + k);
    words.push_back(0x7fffffffu - k);
    words.push_back(k * 61357u);  // through the whole range (61357 · 70000 ≈ 2³²)
  }
  std::vector<double> out(words.size());
  wordNormals(words.data(), static_cast<int>(words.size()), out.data());
  for (std::size_t i = 0; i < words.size(); ++i)
    ASSERT_EQ(out[i], wordNormal(static_cast<std::uint32_t>(words[i]))) << "word " << words[i];
}

// The float32 quantile against the double-precision Φ⁻¹ of the same u = (m + ½)·2⁻³²
// (uncertainty::normalQuantile, Halley-refined on erfc; the lower tail's v = (2n + 1)·2⁻³³ is
// exact in double). The bound 2e-6 is the sum of the error terms of docs/pmu.md §2 (≤ 1.8e-6 in
// the centre: the fit 3.5e-7, x 1.2e-7, the polynomial's roundings 1.1e-6, w 1.7e-7, the last
// product 6e-8; ≤ 1.7e-6 in the tail).
TEST(PmuSamplerTest, QuantileIsWithinItsErrorBoundOfTheDoubleQuantile) {
  constexpr double kBound = 2e-6;
  double worst = 0.0;
  std::uint64_t worst_word = 0;
  long checked = 0;
  const auto check = [&](std::uint64_t m) {
    const std::uint64_t n = m < 0x80000000u ? m : 0xffffffffu - m;  // distance from the end
    const double v = (2.0 * static_cast<double>(n) + 1.0) * 0x1.0p-33;
    const double exact =
        m < 0x80000000u ? uncertainty::normalQuantile(v) : -uncertainty::normalQuantile(v);
    const double z = wordNormal(static_cast<std::uint32_t>(m));
    ASSERT_EQ(z < 0.0, exact < 0.0) << "word " << m;
    const double error = std::fabs(z - exact) / std::fabs(exact);
    if (error > worst) {
      worst = error;
      worst_word = m;
    }
    ++checked;
  };
  for (std::uint64_t k = 0; k < (1u << 16); ++k) {
    check(k);                // the lower tail, z down to −6.34
    check(0xffffffffu - k);  // the upper tail
    check(0x80000000u + k);  // the centre: z from 2.9e-10 on
    check(0x7fffffffu - k);
  }
  for (std::uint64_t m = 12345; m < (std::uint64_t{1} << 32); m += 4099) check(m);
  EXPECT_EQ(checked, 4L * 65536 + 1047806);
  EXPECT_LT(worst, kBound) << "at word " << worst_word;
}

// The pruning's hard bound (docs/pmu.md §3): no word gives |z| > kNormalDrawBound, the two
// extreme words give exactly ∓kNormalDrawBound, and word 2³² − 1 − m gives −z(m). Every one
// of the 2³² words is computed (the transform is not monotone in its last ulps, so the ends
// alone would not prove the bound).
TEST(PmuSamplerTest, NoWordGivesANormalBeyondTheDrawBound) {
  EXPECT_EQ(wordNormal(0), -kNormalDrawBound);
  EXPECT_EQ(wordNormal(0xffffffffu), kNormalDrawBound);
  // Φ⁻¹(2⁻³³) = −6.337958: the bound is the quantile of the extreme u within the error bound.
  EXPECT_NEAR(kNormalDrawBound, -uncertainty::normalQuantile(0x1.0p-33), 2e-6 * 6.34);
  constexpr int kChunk = 1 << 16;
  std::vector<std::uint64_t> upper(kChunk), lower(kChunk);
  std::vector<double> z_upper(kChunk), z_lower(kChunk);
  double largest = 0.0;
  long mirrored = 0;
  for (std::uint64_t base = 0x80000000u; base < (std::uint64_t{1} << 32); base += kChunk) {
    for (int i = 0; i < kChunk; ++i) {
      upper[i] = base + static_cast<std::uint64_t>(i);
      lower[i] = 0xffffffffu - upper[i];
    }
    wordNormals(upper.data(), kChunk, z_upper.data());
    wordNormals(lower.data(), kChunk, z_lower.data());
    for (int i = 0; i < kChunk; ++i) {
      largest = std::max({largest, std::fabs(z_upper[i]), std::fabs(z_lower[i])});
      mirrored += z_lower[i] == -z_upper[i];
    }
  }
  EXPECT_EQ(largest, kNormalDrawBound);
  EXPECT_EQ(mirrored, 1L << 31);
}

TEST(PmuSamplerTest, CountersOfDifferentTrialsAndSlotsAreDistinct) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t t = 0; t < 50; ++t)
    for (int slot = 0; slot < kSlotsPerTrial; ++slot) seen.insert(slotCounter(t, slot));
  EXPECT_EQ(seen.size(), 50u * kSlotsPerTrial);
  // Different slots, trials, seeds, streams and positions give different normals.
  const double base = slotNormal(1, 2, 3, 4, 0);
  EXPECT_NE(base, slotNormal(1, 2, 3, 5, 0));
  EXPECT_NE(base, slotNormal(1, 2, 4, 4, 0));
  EXPECT_NE(base, slotNormal(1, 3, 3, 4, 0));
  EXPECT_NE(base, slotNormal(2, 2, 3, 4, 0));
  EXPECT_NE(base, slotNormal(1, 2, 3, 4, 1));
  EXPECT_NE(base, slotNormal(1, 2, 3, 4, 4));  // the next call's word 0
}

// 10^6 batched normals (9 per trial: every word of a call, three calls) against N(0, 1).
// Every threshold is 5 standard errors of the statistic (a false alarm ≈ 6e-7 each), or the KS
// α = 1e-6 quantile.
TEST(PmuSamplerTest, BatchedNormalsFollowTheStandardNormalDistribution) {
  constexpr int kN = 9;
  constexpr int kBlock = 256;
  constexpr long kTrials = 111112;  // 9 · 111112 ≈ 10^6 normals
  constexpr double kSigmas = 5.0;
  std::vector<double> out(kN * kBlock);
  std::vector<std::uint64_t> words(static_cast<std::size_t>(slotWordsSize(kN, kBlock)));
  std::vector<double> z;
  z.reserve(kN * kTrials);
  // Σ z_a·z_b per trial: words 0, 1 and 2, 3 of the first call; word 3 of a call and word 0 of
  // the next.
  double cross_01 = 0.0, cross_23 = 0.0, cross_34 = 0.0;
  for (long t0 = 0; t0 < kTrials; t0 += kBlock) {
    const int count = static_cast<int>(std::min<long>(kBlock, kTrials - t0));
    drawSlotNormals(5, 11, 3, kN, static_cast<std::uint64_t>(t0), count, out.data(), kBlock,
                    words.data());
    for (int i = 0; i < count; ++i) {
      for (int j = 0; j < kN; ++j) z.push_back(out[j * kBlock + i]);
      cross_01 += out[i] * out[kBlock + i];
      cross_23 += out[2 * kBlock + i] * out[3 * kBlock + i];
      cross_34 += out[3 * kBlock + i] * out[4 * kBlock + i];
    }
  }
  const double m = static_cast<double>(z.size());
  double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0, largest = 0.0;
  long beyond_tail = 0, beyond_4 = 0;
  for (double v : z) {
    s1 += v;
    s2 += v * v;
    s3 += v * v * v;
    s4 += v * v * v * v;
    largest = std::max(largest, std::fabs(v));
    beyond_tail += std::fabs(v) > kTailPolynomial;
    beyond_4 += std::fabs(v) > 4.0;
  }
  // Raw moments of N(0, 1): E z = 0 (SE 1/√M), E z² = 1 (Var z² = 2), E z³ = 0 (Var z³ = 15),
  // E z⁴ = 3 (Var z⁴ = 105 − 9 = 96).
  EXPECT_NEAR(s1 / m, 0.0, kSigmas / std::sqrt(m));
  EXPECT_NEAR(s2 / m, 1.0, kSigmas * std::sqrt(2.0 / m));
  EXPECT_NEAR(s3 / m, 0.0, kSigmas * std::sqrt(15.0 / m));
  EXPECT_NEAR(s4 / m, 3.0, kSigmas * std::sqrt(96.0 / m));
  // Independence within a call and across calls: E z_a z_b = 0, SE 1/√T.
  const double trials = static_cast<double>(kTrials);
  EXPECT_NEAR(cross_01 / trials, 0.0, kSigmas / std::sqrt(trials));
  EXPECT_NEAR(cross_23 / trials, 0.0, kSigmas / std::sqrt(trials));
  EXPECT_NEAR(cross_34 / trials, 0.0, kSigmas / std::sqrt(trials));
  // The tail polynomial and the far tail: counts beyond 3.1 and 4 are binomial
  // (SE √(M p (1 − p))).
  for (const auto& [limit, count] :
       {std::pair<double, long>{kTailPolynomial, beyond_tail}, {4.0, beyond_4}}) {
    const double p = 2.0 * uncertainty::normalCdf(-limit);
    EXPECT_NEAR(static_cast<double>(count), m * p, kSigmas * std::sqrt(m * p * (1.0 - p)))
        << "beyond " << limit;
  }
  EXPECT_LE(largest, kNormalDrawBound);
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

}  // namespace
}  // namespace sepmon::monitor::pmu
