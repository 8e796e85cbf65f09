// Validation statistics on synthetic frames whose truth is drawn from the stated uncertainty.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sepmon/monitor/validation.hpp"

namespace sepmon::monitor {
namespace {

ValidationFrame frameWithError(long i, double error, double u, double lambda, Verdict v) {
  ValidationFrame f;
  f.frame = i;
  f.d_true = 1.0;
  f.d = 1.0 + error;
  f.u_d = u;
  f.lo = f.d - 1.959964 * u;
  f.hi = f.d + 1.959964 * u;
  f.has_interval = true;
  f.lambda = lambda;
  f.verdict = v;
  f.evidence_complete = v != Verdict::kUnknown;
  return f;
}

TEST(ValidationStatsTest, HonestIntervalsCoverAtTheirNominalRate) {
  // Errors drawn from N(0, u): coverage ~ Binomial(n, 0.95)/n, standard error
  // sqrt(0.95 * 0.05 / n) = 0.0022 at n = 10^4; 4 standard errors = 0.0087.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  std::vector<ValidationFrame> frames;
  const long n = 10000;
  for (long i = 0; i < n; ++i) {
    const double u = 0.005 + 0.02 * static_cast<double>(i % 7) / 6.0;  // u varies per frame
    frames.push_back(frameWithError(i, u * normal(rng), u, 0.5, Verdict::kSafe));
  }
  const ValidationStats s = computeValidationStats(frames);
  EXPECT_EQ(s.with_evidence, n);
  EXPECT_NEAR(s.coverage, 0.95, 4 * std::sqrt(0.95 * 0.05 / n));
  EXPECT_DOUBLE_EQ(s.coverage, s.coverage_all);
  // The 95th percentile of |z| estimates 1.96 with standard error
  // sqrt(p (1 - p) / n) / (2 phi(1.96)) = 0.0022 / 0.117 = 0.019, i.e. 0.95 % of 1.96.
  EXPECT_LT(s.discrepancy, 4 * 0.0095);
  EXPECT_EQ(s.missed_dangers, 0);
  EXPECT_EQ(s.false_alarms, 0);
}

TEST(ValidationStatsTest, OverconfidentIntervalsShowAsLowCoverageAndLargeDiscrepancy) {
  // Stated u half the actual spread: coverage P(|z| <= 0.98) = 0.673, q95 = 3.92.
  std::mt19937_64 rng(8);
  std::normal_distribution<double> normal;
  std::vector<ValidationFrame> frames;
  for (long i = 0; i < 10000; ++i)
    frames.push_back(frameWithError(i, 0.02 * normal(rng), 0.01, 0.5, Verdict::kSafe));
  const ValidationStats s = computeValidationStats(frames);
  EXPECT_NEAR(s.coverage, 0.673, 0.02);
  EXPECT_NEAR(s.discrepancy, 1.0, 0.05);
}

TEST(ValidationStatsTest, FramesWithoutEvidenceAreNotClaimsButDangersAreStillCounted) {
  std::vector<ValidationFrame> frames;
  frames.push_back(frameWithError(0, 0.0, 0.01, 0.5, Verdict::kSafe));     // covered
  frames.push_back(frameWithError(1, 0.5, 0.01, 0.5, Verdict::kUnknown));  // not a claim
  frames.push_back(frameWithError(2, 0.0, 0.01, 1.2, Verdict::kSafe));     // missed danger
  frames.push_back(frameWithError(3, 0.0, 0.01, 1.2, Verdict::kWarning));  // missed danger
  frames.push_back(frameWithError(4, 0.0, 0.01, 0.5, Verdict::kUnsafe));   // false alarm
  frames.push_back(frameWithError(5, 0.0, 0.01, 1.2, Verdict::kUnknown));  // danger, stopped
  frames.push_back(frameWithError(6, 0.5, 0.01, 0.5, Verdict::kUnsafe));   // false alarm ...
  frames.back().evidence_complete = false;  // ... on incomplete evidence: not a claim
  const ValidationStats s = computeValidationStats(frames);
  EXPECT_EQ(s.frames, 7);
  EXPECT_EQ(s.with_interval, 7);
  EXPECT_EQ(s.with_evidence, 4);
  EXPECT_EQ(s.unknown, 2);
  EXPECT_DOUBLE_EQ(s.coverage, 1.0);
  EXPECT_DOUBLE_EQ(s.coverage_all, 5.0 / 7.0);
  EXPECT_EQ(s.true_dangers, 3);
  EXPECT_EQ(s.missed_dangers, 2);
  EXPECT_EQ(s.false_alarms, 2);
}

// An AR(1) series of honest normalised errors, z_t = φ z_{t-1} + sqrt(1 - φ²) ε_t (unit
// variance), as frames whose errors share slowly changing parts.
std::vector<ValidationFrame> correlatedHonestFrames(long n, double phi, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  std::vector<ValidationFrame> frames;
  double z = normal(rng);
  for (long i = 0; i < n; ++i) {
    z = phi * z + std::sqrt(1.0 - phi * phi) * normal(rng);
    frames.push_back(frameWithError(i, 0.01 * z, 0.01, 0.5, Verdict::kSafe));
  }
  return frames;
}

TEST(ValidationStatsTest, BootstrapIntervalsWidenWithTheCorrelationBetweenFrames) {
  // 300 claims (a run's worth) with errors correlated over about 10 frames (φ = 0.9). The
  // spread of q95 over 400 independent runs is the truth the bootstrap interval of one run
  // must match. A moving-block bootstrap underestimates a variance by about the integrated
  // correlation time ((1 + φ)/(1 − φ) = 19 frames for the errors themselves, less for the
  // exceedances a quantile counts) over the block length of 30, and its own estimate scatters
  // by about sqrt(block/n) ≈ 30 % per run: its half-width/1.96, averaged over 20 runs, is
  // asserted within a factor 2 of the truth. An iid bootstrap (blocks of 1) ignores the
  // correlation: it estimates the independent-sample SE, sqrt(0.95·0.05/n)/(2φ(1.96)) = 0.108,
  // while the truth is about 2.3 times that; the block bootstrap must be clearly wider (1.3×).
  std::mt19937_64 rng(11);
  const long n = 300;
  std::vector<double> q95;
  for (int run = 0; run < 400; ++run)
    q95.push_back(
        computeValidationStats(correlatedHonestFrames(n, 0.9, rng), 0.95, 0).q95_normalised);
  double mean = 0.0, var = 0.0;
  for (double q : q95) mean += q / q95.size();
  for (double q : q95) var += (q - mean) * (q - mean) / (q95.size() - 1);
  const double sd_true = std::sqrt(var);

  double sd_block = 0.0, sd_iid = 0.0;
  int holds = 0;
  const int runs = 20;
  for (int run = 0; run < runs; ++run) {
    const std::vector<ValidationFrame> frames = correlatedHonestFrames(n, 0.9, rng);
    const ValidationStats block = computeValidationStats(frames);
    const ValidationStats iid = computeValidationStats(frames, 0.95, 1);
    EXPECT_EQ(block.bootstrap_block, kBootstrapBlockFrames);
    EXPECT_LT(block.coverage_ci[0], block.coverage_ci[1]);
    sd_block += (block.q95_normalised_ci[1] - block.q95_normalised_ci[0]) / (2 * 1.96) / runs;
    sd_iid += (iid.q95_normalised_ci[1] - iid.q95_normalised_ci[0]) / (2 * 1.96) / runs;
    if (block.q95_normalised_ci[0] <= 1.959964 && 1.959964 <= block.q95_normalised_ci[1]) ++holds;
    // The discrepancy interval is that of q95 mapped through |q/1.96 - 1|.
    const double a = std::fabs(block.q95_normalised_ci[0] / 1.959964 - 1.0);
    const double b = std::fabs(block.q95_normalised_ci[1] / 1.959964 - 1.0);
    EXPECT_NEAR(block.discrepancy_ci[1], std::max(a, b), 1e-6);
    EXPECT_NEAR(block.discrepancy_ci[0],
                block.q95_normalised_ci[0] <= 1.959964 && 1.959964 <= block.q95_normalised_ci[1]
                    ? 0.0
                    : std::min(a, b),
                1e-6);
  }
  std::printf("q95 spread over runs %.3f; bootstrap: blocks %.3f, iid %.3f; 1.96 held %d/%d\n",
              sd_true, sd_block, sd_iid, holds, runs);
  EXPECT_GT(sd_block, 0.5 * sd_true);
  EXPECT_LT(sd_block, 2.0 * sd_true);
  EXPECT_GT(sd_block, 1.3 * sd_iid);
  EXPECT_NEAR(sd_iid, 0.108, 0.108 / 3);  // the 20-run mean of an estimate scattering ≈ 30 %
}

TEST(ValidationStatsTest, BootstrapIntervalsNeedFiveBlocksAndMatchTheIndependentCase) {
  // 54 claims (the demo's) are fewer than five blocks of 30: no interval.
  std::mt19937_64 rng(5);
  const ValidationStats few = computeValidationStats(correlatedHonestFrames(54, 0.0, rng));
  EXPECT_EQ(few.bootstrap_block, 0);
  EXPECT_EQ(few.q95_normalised_ci[0], 0.0);
  EXPECT_EQ(few.q95_normalised_ci[1], 0.0);
  // 300 independent honest claims: SE(q95) = sqrt(0.95 * 0.05 / n) / (2 phi(1.96)) = 0.107. The
  // interval's half-width / 1.96, averaged over 20 runs, within a factor 1.5 of it (blocks of
  // 30 in 300 leave the bootstrap about sqrt(30/300) = 30 % scatter per run, 7 % over 20).
  double sd = 0.0;
  for (int run = 0; run < 20; ++run) {
    const ValidationStats s = computeValidationStats(correlatedHonestFrames(300, 0.0, rng));
    ASSERT_EQ(s.bootstrap_block, kBootstrapBlockFrames);
    sd += (s.q95_normalised_ci[1] - s.q95_normalised_ci[0]) / (2 * 1.96) / 20;
  }
  const double se = std::sqrt(0.95 * 0.05 / 300) / (2 * 0.05844);
  std::printf("independent claims: bootstrap sd %.3f, analytic %.3f\n", sd, se);
  EXPECT_GT(sd, se / 1.5);
  EXPECT_LT(sd, se * 1.5);
}

}  // namespace
}  // namespace sepmon::monitor
