// Conservation (Type B) estimator: recovers injected per-keypoint noise from bone-length
// spreads, rejects outlier frames, flags a length jump and a warm-up.
#include "sepmon/perception/conservation_estimator.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "keypoint_test_support.hpp"

namespace sepmon::perception {
namespace {

using geometry::PoseModel;
using geometry::Skeleton;

const Skeleton& body25() { return Skeleton::get(PoseModel::kBody25); }

// Per-keypoint noise to inject: a fixed pattern in [10, 18] mm (per axis), neighbours
// differing by up to 1.8×.
std::vector<double> injectedSigma() {
  std::vector<double> s(25);
  for (int k = 0; k < 25; ++k)
    s[static_cast<std::size_t>(k)] = 0.010 + 0.008 * ((k * 7) % 11) / 10.0;
  return s;
}

struct NoisyStream {
  std::vector<double> sigma;
  double p_missing = 0.05;  // per keypoint and frame
  double p_outlier = 0.01;  // per frame: one keypoint off by 0.25 m
  std::mt19937 rng{12345};

  HumanObservation frame(int i) {
    const std::vector<Vec3> truth = testing::walkingBody25(i / 30.0);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    HumanObservation obs;
    obs.reset(PoseModel::kBody25, 25);
    for (std::size_t k = 0; k < 25; ++k) {
      if (u(rng) < p_missing) continue;
      const Vec3 e(g(rng), g(rng), g(rng));
      // No Type A covariance: the whole spread is Type B.
      obs.set(static_cast<int>(k), truth[k] + sigma[k] * e, Mat3::Zero(), 1.0,
              KeypointSource::kTriangulated, 2);
    }
    if (u(rng) < p_outlier) {
      const auto k = static_cast<std::size_t>(rng() % 25);
      if (obs.valid[k]) obs.p_world[k] += Vec3(0.25, -0.1, 0.05);
    }
    return obs;
  }
};

// Covariance of the per-keypoint variances x = σ² that the weighted least squares solves,
// Cov(x) = (AᵀWA)⁻¹ with W = diag(1/var(s²_p)) and var(s²_p) = 2·s2_total_p²/(n_p - 1): the
// sampling error of each pair's measured length variance (its whole variance, Type A included).
// `col` maps keypoints to the unknowns (-1: on no pair).
MatX solveCovariance(const std::vector<LengthPair>& pairs, const std::vector<double>& s2_total,
                     const ConservationReport& run, std::vector<int>* col) {
  col->assign(25, -1);
  int unknowns = 0;
  for (const LengthPair& p : pairs)
    for (int k : {p.a, p.b})
      if ((*col)[static_cast<std::size_t>(k)] < 0) (*col)[static_cast<std::size_t>(k)] = unknowns++;
  MatX AtWA = MatX::Zero(unknowns, unknowns);
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const double var_s2 = 2.0 * s2_total[i] * s2_total[i] / (run.pairs[i].samples - 1);
    const int a = (*col)[static_cast<std::size_t>(pairs[i].a)],
              b = (*col)[static_cast<std::size_t>(pairs[i].b)];
    AtWA(a, a) += 1.0 / var_s2;
    AtWA(b, b) += 1.0 / var_s2;
    AtWA(a, b) += 1.0 / var_s2;
    AtWA(b, a) += 1.0 / var_s2;
  }
  return AtWA.ldlt().solve(MatX::Identity(unknowns, unknowns));
}

TEST(ConservationEstimatorTest, RecoversInjectedPerKeypointSigmaWithin15Percent) {
  NoisyStream stream;
  stream.sigma = injectedSigma();
  stream.p_missing = 0.02;
  ConservationConfig config;
  config.solve_every_frames = 1000;  // only the whole-run estimate is checked
  ConservationEstimator estimator(body25(), config);
  const int frames = 15000;
  for (int i = 0; i < frames; ++i) estimator.add(stream.frame(i));
  const ConservationReport run = estimator.wholeRun();
  ASSERT_TRUE(run.reliable);

  // Why 15000 frames: each pair's variance estimate has relative standard error
  // sqrt(2/(n-1)) ≈ 1.2 % at n ≈ 0.96·15000 (both ends valid). The feet hang on single
  // equations (heel–toe, heel–ankle) at the end of long chains, which need that many. Propagating
  // those errors through the weighted least squares, Cov(x) = (AᵀWA)⁻¹ with W = diag(1/var(s²_p)),
  // gives the standard error of each σ̂_k = sqrt(x_k); asserting it below 5 % of σ_k makes the 15 %
  // tolerance at least 3 standard errors, so a pass is not luck.
  const auto& pairs = estimator.pairs();
  std::vector<double> s2(pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i)
    s2[i] = std::pow(stream.sigma[static_cast<std::size_t>(pairs[i].a)], 2) +
            std::pow(stream.sigma[static_cast<std::size_t>(pairs[i].b)], 2);
  std::vector<int> col;
  const MatX cov_x = solveCovariance(pairs, s2, run, &col);

  int checked = 0;
  double worst = 0.0;
  for (int k = 0; k < 25; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    if (col[kk] < 0) {
      EXPECT_FALSE(run.sigma_known[kk]) << body25().keypointNames()[kk];
      continue;
    }
    ASSERT_TRUE(run.sigma_known[kk]);
    const double truth = stream.sigma[kk];
    // SE(σ̂)/σ = SE(σ̂²)/(2σ²).
    const double se_rel = std::sqrt(cov_x(col[kk], col[kk])) / (2.0 * truth * truth);
    EXPECT_LT(se_rel, 0.05) << "test design: " << body25().keypointNames()[kk];
    std::printf("  %-10s sigma %.4f est %.4f  SE %.3f\n", body25().keypointNames()[kk].c_str(),
                truth, run.sigma_m[kk], se_rel);
    const double rel = std::abs(run.sigma_m[kk] - truth) / truth;
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 0.15) << body25().keypointNames()[kk] << " estimated " << run.sigma_m[kk]
                         << " injected " << truth;
    ++checked;
  }
  EXPECT_GE(checked, 21);  // all but keypoints on no pair (small toes)
  RecordProperty("worst_relative_sigma_error", std::to_string(worst));
  std::printf("conservation: worst |σ̂-σ|/σ = %.3f over %d keypoints\n", worst, checked);

  // u_s is the measured spread: for a bone, sqrt(σ_a² + σ_b²) to first order.
  const int forearm = body25().segmentIndex("right_forearm");
  for (const SegmentUncertainty& u : run.pairs) {
    if (u.segment != forearm) continue;
    const double expected = std::hypot(stream.sigma[3], stream.sigma[4]);
    EXPECT_NEAR(u.u_m, expected, 0.03 * expected);  // ≈ 5 SE of a std from 14000 samples
    EXPECT_NEAR(u.u_rel, u.u_m / 0.27, 1e-3);
    EXPECT_GT(u.outliers, 0);  // the injected gross errors were rejected, not averaged in
  }
}

TEST(ConservationEstimatorTest, TypeBIsTheLengthSpreadBeyondWhatTypeAPredictsAlongEachBone) {
  // Each keypoint is seen along its own 'camera ray' with a depth error of 16 mm at the far end
  // of the person's path and 8 mm at the near end (a D435 at 2.1 and 1.5 m; lateral 4 mm): the
  // Type A covariance, anisotropic, changing over the run, and honest. Some keypoints carry an
  // extra isotropic error that Type A does not describe: 12 mm on the right arm and hip, 0
  // elsewhere. The estimator must find the extra error alone, so that Type A + B is honest.
  // The along-bone expansion holds for pairs much longer than their error; pairs shorter than
  // ten times their whole error (the skull's, the pelvis's) are second order and not checked,
  // nor are keypoints on them only.
  const std::vector<int> extra_on{3, 4, 9};  // RElbow, RWrist, RHip
  std::vector<double> extra(25, 0.0);
  for (int k : extra_on) extra[static_cast<std::size_t>(k)] = 0.012;
  std::vector<Vec3> ray(25);
  std::mt19937 rng(777);
  std::normal_distribution<double> g(0.0, 1.0);
  for (Vec3& r : ray) r = Vec3(g(rng), g(rng), 0.3 * g(rng)).normalized();
  auto typeA = [&](std::size_t k, int frame) {
    const double depth = 0.012 + 0.004 * std::sin(2.0 * M_PI * frame / 900.0);
    const double lateral = 0.004;
    return Mat3(lateral * lateral * Mat3::Identity() +
                (depth * depth - lateral * lateral) * ray[k] * ray[k].transpose());
  };
  ConservationConfig config;
  config.solve_every_frames = 1000;  // only the whole-run estimate is checked
  ConservationEstimator estimator(body25(), config);
  const int frames = 15000;
  // Per pair, the mean along-bone Type A variance of the stream (for the expected sampling
  // error), accumulated beside the estimator.
  const auto& pairs = estimator.pairs();
  std::vector<double> along(pairs.size(), 0.0), length(pairs.size(), 0.0), trace(pairs.size(), 0.0);
  HumanObservation obs;
  for (int i = 0; i < frames; ++i) {
    const std::vector<Vec3> truth = testing::walkingBody25(i / 30.0);
    obs.reset(PoseModel::kBody25, 25);
    for (std::size_t k = 0; k < 25; ++k) {
      const Mat3 cov = typeA(k, i);
      const Vec3 e_a = Eigen::LLT<Mat3>(cov).matrixL() * Vec3(g(rng), g(rng), g(rng));
      const Vec3 e_b = extra[k] * Vec3(g(rng), g(rng), g(rng));
      obs.set(static_cast<int>(k), truth[k] + e_a + e_b, cov, 1.0, KeypointSource::kLifted, 1);
    }
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const auto a = static_cast<std::size_t>(pairs[p].a), b = static_cast<std::size_t>(pairs[p].b);
      const Vec3 u = (truth[a] - truth[b]).normalized();
      along[p] += u.dot((obs.cov[a] + obs.cov[b]) * u) / frames;
      length[p] += (truth[a] - truth[b]).norm() / frames;
      trace[p] += (obs.cov[a] + obs.cov[b]).trace() / frames;
    }
    estimator.add(obs);
  }
  const ConservationReport run = estimator.wholeRun();
  ASSERT_TRUE(run.reliable);
  std::vector<double> s2(pairs.size());
  std::vector<bool> linear(25, false);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    s2[p] = along[p] + std::pow(extra[static_cast<std::size_t>(pairs[p].a)], 2) +
            std::pow(extra[static_cast<std::size_t>(pairs[p].b)], 2);
    if (length[p] < 10.0 * std::sqrt(trace[p] + s2[p] - along[p])) continue;
    linear[static_cast<std::size_t>(pairs[p].a)] = linear[static_cast<std::size_t>(pairs[p].b)] =
        true;
    // The pair reports what its Type A predicts along the true bone. What is left of the
    // measured direction's tilt is of order (σ/L)² ≤ 1 % of the pair's variance.
    EXPECT_NEAR(std::pow(run.pairs[p].u_type_a_m, 2), along[p], 0.02 * s2[p]) << p;
  }
  std::vector<int> col;
  const MatX cov_x = solveCovariance(pairs, s2, run, &col);
  int checked = 0;
  for (std::size_t k = 0; k < 25; ++k) {
    if (col[k] < 0) continue;
    ASSERT_TRUE(run.sigma_known[k]);
    if (!linear[k]) continue;
    // In variance space, so that the keypoints without an extra error are tested too: the
    // estimate within 4 standard errors of the injected σ². (The NNLS bound at 0 only pulls
    // the no-extra estimates toward the truth.)
    const double se = std::sqrt(cov_x(col[k], col[k]));
    const double est2 = run.sigma_m[k] * run.sigma_m[k], truth2 = extra[k] * extra[k];
    std::printf("  %-10s extra %.4f est %.4f  SE(sigma^2) %.2e\n",
                body25().keypointNames()[k].c_str(), extra[k], run.sigma_m[k], se);
    EXPECT_LT(se, 0.25 * 0.012 * 0.012) << "test design: " << body25().keypointNames()[k];
    EXPECT_NEAR(est2, truth2, 4.0 * se) << body25().keypointNames()[k];
    ++checked;
  }
  EXPECT_GE(checked, 14);  // neck, shoulders, arms, hips, legs (not the skull nor the feet)
}

TEST(ConservationEstimatorTest, MixedTypeALevelsInOneWindowDoNotHideTypeB) {
  // Each frame, each keypoint's Type A is 8 mm (70 %) or 40 mm (30 %) per axis: the wrist
  // switching between fused and one-camera lifts. A gate on the window's spread alone trims the
  // 40 mm frames' lengths while their whole Type A is subtracted, and Type B vanishes. Extra
  // error: 15 mm on RElbow, RWrist, RHip. A body three times larger keeps the bones long
  // against the errors, so that only the mixture is tested, not the second-order terms.
  const std::vector<int> extra_on{3, 4, 9};
  std::vector<double> extra(25, 0.0);
  for (int k : extra_on) extra[static_cast<std::size_t>(k)] = 0.015;
  std::mt19937 rng(4242);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  ConservationConfig config;
  config.solve_every_frames = 1000;
  ConservationEstimator estimator(body25(), config);
  const auto& pairs = estimator.pairs();
  const int frames = 15000;
  // Per pair: the mean along-bone Type A variance, its mean square (the mixture's kurtosis sets
  // the sampling error of a variance), and the mean length.
  std::vector<double> a1(pairs.size(), 0.0), a2(pairs.size(), 0.0), length(pairs.size(), 0.0);
  HumanObservation obs;
  std::vector<double> var_a(25);
  for (int i = 0; i < frames; ++i) {
    const std::vector<Vec3> truth =
        testing::walkingBody25(i / 30.0, Vec3(-0.4, 0.2, 0.0), 0.6, 3.0);
    obs.reset(PoseModel::kBody25, 25);
    for (std::size_t k = 0; k < 25; ++k) {
      const double sigma = uni(rng) < 0.3 ? 0.040 : 0.008;
      var_a[k] = sigma * sigma;
      const Vec3 e = sigma * Vec3(g(rng), g(rng), g(rng)) + extra[k] * Vec3(g(rng), g(rng), g(rng));
      obs.set(static_cast<int>(k), truth[k] + e, var_a[k] * Mat3::Identity(), 1.0,
              KeypointSource::kFused, 2);
    }
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const double v =
          var_a[static_cast<std::size_t>(pairs[p].a)] + var_a[static_cast<std::size_t>(pairs[p].b)];
      a1[p] += v / frames;
      a2[p] += v * v / frames;
      length[p] += (truth[static_cast<std::size_t>(pairs[p].a)] -
                    truth[static_cast<std::size_t>(pairs[p].b)])
                       .norm() /
                   frames;
    }
    estimator.add(obs);
  }
  const ConservationReport run = estimator.wholeRun();
  ASSERT_TRUE(run.reliable);
  // solveCovariance takes var(s²) = 2 s2_eff²/(n - 1); for a Gaussian scale mixture
  // var((L - L̄)²) = 3 E[v²] - E[v]², with v the frame's whole variance along the bone.
  std::vector<double> s2_eff(pairs.size());
  std::vector<bool> on_long_pair(25, false);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const double x = std::pow(extra[static_cast<std::size_t>(pairs[p].a)], 2) +
                     std::pow(extra[static_cast<std::size_t>(pairs[p].b)], 2);
    const double ev = a1[p] + x, ev2 = a2[p] + 2.0 * x * a1[p] + x * x;
    s2_eff[p] = std::sqrt((3.0 * ev2 - ev * ev) / 2.0);
    if (length[p] >= 10.0 * std::sqrt(3.0 * ev))
      on_long_pair[static_cast<std::size_t>(pairs[p].a)] =
          on_long_pair[static_cast<std::size_t>(pairs[p].b)] = true;
  }
  std::vector<int> col;
  const MatX cov_x = solveCovariance(pairs, s2_eff, run, &col);
  int checked = 0;
  for (std::size_t k = 0; k < 25; ++k) {
    if (col[k] < 0 || !on_long_pair[k]) continue;
    const double se = std::sqrt(cov_x(col[k], col[k]));
    const double est2 = run.sigma_m[k] * run.sigma_m[k], truth2 = extra[k] * extra[k];
    // The test can tell 15 mm from none: 4 standard errors below the injected variance.
    EXPECT_LT(4.0 * se, 0.015 * 0.015) << "test design: " << body25().keypointNames()[k];
    EXPECT_NEAR(est2, truth2, 4.0 * se)
        << body25().keypointNames()[k] << " sigma " << run.sigma_m[k];
    ++checked;
  }
  for (int k : extra_on) EXPECT_TRUE(on_long_pair[static_cast<std::size_t>(k)]) << k;
  EXPECT_GE(checked, 14);
}

TEST(ConservationEstimatorTest, AFewGrossLengthsDoNotSetTheWindowsTypeB) {
  // Honest Type A of 10 mm per axis everywhere, an extra 12 mm that Type A does not describe on
  // RElbow, RWrist and RHip, and, in 3 % of the frames, a 100 mm error on LShoulder whose
  // covariance still says 10 mm (a depth from the wrong surface that passed the depth gate).
  // The window's Type B must find the 12 mm and must not spread the rare gross errors over
  // every frame of LShoulder. A pooled var(L) − mean(Type A) (what wholeRun() keeps) does.
  const std::vector<int> extra_on{3, 4, 9};
  std::vector<double> extra(25, 0.0);
  for (int k : extra_on) extra[static_cast<std::size_t>(k)] = 0.012;
  const int shoulder = 5;  // LShoulder
  const double sigma_a = 0.010, gross = 0.100, p_gross = 0.03;
  std::mt19937 rng(9090);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  ConservationConfig config;
  config.window_frames = 3000;
  config.warmup_frames = 90;
  config.solve_every_frames = 3000;  // the window's estimate after the last frame
  ConservationEstimator estimator(body25(), config);
  const auto& pairs = estimator.pairs();
  const int frames = 3000;
  HumanObservation obs;
  for (int i = 0; i < frames; ++i) {
    const std::vector<Vec3> truth = testing::walkingBody25(i / 30.0);
    obs.reset(PoseModel::kBody25, 25);
    for (std::size_t k = 0; k < 25; ++k) {
      Vec3 e = sigma_a * Vec3(g(rng), g(rng), g(rng)) + extra[k] * Vec3(g(rng), g(rng), g(rng));
      if (static_cast<int>(k) == shoulder && uni(rng) < p_gross)
        e += gross * Vec3(g(rng), g(rng), g(rng)).normalized();
      obs.set(static_cast<int>(k), truth[k] + e, sigma_a * sigma_a * Mat3::Identity(), 1.0,
              KeypointSource::kFused, 2);
    }
    estimator.add(obs);
  }
  const ConservationReport& w = estimator.window();
  const ConservationReport run = estimator.wholeRun();
  ASSERT_TRUE(w.reliable);
  // Standard errors: the window's excess comes from the median of the normalised deviations,
  // whose scale estimate has 1/0.3675 the variance of a standard deviation's (the MAD's
  // efficiency for a normal sample); solveCovariance takes the Gaussian var(s²) = 2 s²/(n-1),
  // so the pairs' s² enter multiplied by sqrt(1/0.3675) = 1.65.
  std::vector<double> s2(pairs.size());
  for (std::size_t p = 0; p < pairs.size(); ++p)
    s2[p] =
        1.65 * (2.0 * sigma_a * sigma_a + std::pow(extra[static_cast<std::size_t>(pairs[p].a)], 2) +
                std::pow(extra[static_cast<std::size_t>(pairs[p].b)], 2));
  std::vector<int> col;
  const MatX cov_x = solveCovariance(pairs, s2, w, &col);
  for (int k : {3, 4, 9, 2, 6, 10, 12}) {  // the extra error, and clean neighbours
    const auto kk = static_cast<std::size_t>(k);
    ASSERT_GE(col[kk], 0);
    const double se = std::sqrt(cov_x(col[kk], col[kk]));
    EXPECT_LT(4.0 * se, 0.012 * 0.012) << "test design: " << body25().keypointNames()[kk];
    EXPECT_NEAR(w.sigma_m[kk] * w.sigma_m[kk], extra[kk] * extra[kk], 4.0 * se)
        << body25().keypointNames()[kk] << " window sigma " << w.sigma_m[kk];
  }
  // LShoulder: 3 % contamination moves the median of |z| from 0.6745 to 0.699 (the clean
  // 97 % must hold half the samples), so the scale of its pairs' lengths reads 3.6 % high and
  // their variance 7.4 %: 0.074 · 2σ_A² of bias in each pair's excess, which the solve shares
  // between the pair's ends. The bound below is that bias in full plus 4 standard errors.
  const auto ks = static_cast<std::size_t>(shoulder);
  const double se_shoulder = std::sqrt(cov_x(col[ks], col[ks]));
  const double bound = 0.074 * 2.0 * sigma_a * sigma_a + 4.0 * se_shoulder;
  std::printf("  LShoulder: window sigma_B %.4f, whole-run (pooled) %.4f, bound %.4f\n",
              w.sigma_m[ks], run.sigma_m[ks], std::sqrt(bound));
  EXPECT_LT(w.sigma_m[ks] * w.sigma_m[ks], bound);
  // The pooled variance takes the gross lengths in (most pass the 4.5σ gate, about 90 mm: the
  // error's component along the bone is 100 mm·|cos|) and fails the bound.
  EXPECT_GT(run.sigma_m[ks] * run.sigma_m[ks], bound) << "the test would not see the difference";
}

TEST(ConservationEstimatorTest, SlidingWindowTracksTheRecentFrames) {
  NoisyStream stream;
  stream.sigma.assign(25, 0.01);
  ConservationConfig config;
  config.window_frames = 400;
  ConservationEstimator estimator(body25(), config);
  for (int i = 0; i < 600; ++i) estimator.add(stream.frame(i));
  for (const SegmentUncertainty& u : estimator.window().pairs) EXPECT_LE(u.samples, 400);
  // Then the noise doubles: the window follows, the whole run lags.
  for (double& s : stream.sigma) s = 0.02;
  for (int i = 600; i < 1400; ++i) estimator.add(stream.frame(i));
  const double w = estimator.window().sigma_m[3];
  const double r = estimator.wholeRun().sigma_m[3];
  // 400 samples: relative SE of σ̂ ≈ a few %, far below the 0.02 vs ≈ 0.017 separation.
  EXPECT_NEAR(w, 0.02, 0.003);
  EXPECT_LT(r, w - 0.002);
}

TEST(ConservationEstimatorTest, FlagsASegmentWhoseLengthJumps) {
  NoisyStream stream;
  stream.sigma.assign(25, 0.01);
  stream.p_outlier = 0.0;
  ConservationEstimator estimator(body25());
  const Skeleton& sk = body25();
  const int forearm = sk.segmentIndex("right_forearm");
  auto pairOf = [&](int segment) {
    for (const SegmentUncertainty& u : estimator.window().pairs)
      if (u.segment == segment) return u;
    return SegmentUncertainty{};
  };
  const int jump_at = 1500;
  int flagged_at = -1;
  for (int i = 0; i < 2500; ++i) {
    HumanObservation obs = stream.frame(i);
    if (i >= jump_at && obs.valid[3] && obs.valid[4]) {
      // From here the tracker reports a wrist 6 cm further along the forearm.
      const Vec3 d = (obs.p_world[4] - obs.p_world[3]).normalized();
      obs.p_world[4] += 0.06 * d;
    }
    estimator.add(obs);
    const SegmentUncertainty u = pairOf(forearm);
    if (i < jump_at) {
      ASSERT_FALSE(u.jump) << "false jump at frame " << i;
    } else if (u.jump && flagged_at < 0) {
      flagged_at = i;
      EXPECT_FALSE(u.reliable);  // the window restarted: warm-up again
    }
  }
  ASSERT_GE(flagged_at, jump_at);
  // jump_frames consecutive outliers, with ~10 % of frames missing one end.
  EXPECT_LE(flagged_at, jump_at + 2 * estimator.config().jump_frames);
  for (const SegmentUncertainty& u : estimator.window().pairs) {
    if (u.segment != forearm) {
      EXPECT_FALSE(u.jump) << "pair " << u.pair;
    }
  }
  const SegmentUncertainty after = pairOf(forearm);
  EXPECT_TRUE(after.reliable);
  EXPECT_NEAR(after.mean_length_m, 0.27 + 0.06, 0.005);
  EXPECT_TRUE(estimator.wholeRun().pairs[static_cast<std::size_t>(after.pair)].jump);
}

// 1 cm per keypoint, nothing missing, no outliers.
NoisyStream cleanStream() {
  NoisyStream stream;
  stream.sigma.assign(25, 0.01);
  stream.p_missing = 0.0;
  stream.p_outlier = 0.0;
  return stream;
}

ConservationConfig warmUp(int frames) {
  ConservationConfig config;
  config.warmup_frames = frames;
  return config;
}

TEST(ConservationEstimatorTest, WarmUpIsNotReliable) {
  NoisyStream stream = cleanStream();
  ConservationEstimator estimator(body25(), warmUp(50));
  for (int i = 0; i < 49; ++i) {
    estimator.add(stream.frame(i));
    EXPECT_FALSE(estimator.window().reliable) << i;
    for (bool r : estimator.window().sigma_reliable) EXPECT_FALSE(r) << i;
  }
  estimator.add(stream.frame(49));
  EXPECT_TRUE(estimator.window().reliable);
  EXPECT_EQ(estimator.window().sigma_reliable, estimator.window().sigma_known);
}

TEST(ConservationEstimatorTest, ARarelySeenKeypointDoesNotHoldBackTheOthers) {
  // Keypoint 24 (RHeel) is seen in one frame of five: its pairs stay below the warm-up, the
  // others pass it; only the keypoints on warmed-up pairs are sigma_reliable.
  NoisyStream stream = cleanStream();
  ConservationEstimator estimator(body25(), warmUp(50));
  for (int i = 0; i < 60; ++i) {
    HumanObservation o = stream.frame(i);
    if (i % 5 != 0) o.valid[24] = false;
    estimator.add(o);
  }
  const ConservationReport& r = estimator.window();
  EXPECT_FALSE(r.reliable);  // not every pair with data is warm
  EXPECT_FALSE(r.sigma_reliable[24]);
  for (int k = 0; k < 25; ++k) {
    bool on_rare_pair_only = true;
    for (const auto& p : estimator.pairs())
      if ((p.a == k || p.b == k) && p.a != 24 && p.b != 24) on_rare_pair_only = false;
    if (k != 24 && !on_rare_pair_only) {
      EXPECT_TRUE(r.sigma_reliable[k]) << k;
    }
  }
}

TEST(ConservationEstimatorTest, TreeAloneCannotSeparateAlternatingSigmas) {
  // Without the rigid pairs the BODY_25 segments form bipartite components: adding t to the
  // σ² of one colour class and subtracting it from the other leaves every var(L) unchanged.
  // The prior then picks the most equal split. Equal σ are recovered; alternating ones are not.
  ConservationConfig tree_only;
  tree_only.use_rigid_pairs = false;
  tree_only.solve_every_frames = 1000;  // only whole-run estimates are checked
  {
    NoisyStream stream;
    stream.sigma.assign(25, 0.015);
    ConservationEstimator estimator(body25(), tree_only);
    for (int i = 0; i < 3000; ++i) estimator.add(stream.frame(i));
    const ConservationReport r = estimator.wholeRun();
    for (int k = 0; k < 25; ++k) {
      if (r.sigma_known[static_cast<std::size_t>(k)]) {
        EXPECT_NEAR(r.sigma_m[static_cast<std::size_t>(k)], 0.015, 0.15 * 0.015) << k;
      }
    }
  }
  // Colour the main component by BFS depth from the neck over the bone pairs: σ = 8 mm on
  // even depths (Neck, RElbow, ...), 20 mm on odd ones (RShoulder, MidHip, ...).
  NoisyStream a, b;
  a.sigma.assign(25, 0.0);
  ConservationEstimator probe(body25(), tree_only);
  std::vector<int> depth(25, -1);
  depth[1] = 0;
  for (int sweep = 0; sweep < 25; ++sweep)
    for (const LengthPair& p : probe.pairs()) {
      if (depth[static_cast<std::size_t>(p.a)] >= 0 && depth[static_cast<std::size_t>(p.b)] < 0)
        depth[static_cast<std::size_t>(p.b)] = depth[static_cast<std::size_t>(p.a)] + 1;
      if (depth[static_cast<std::size_t>(p.b)] >= 0 && depth[static_cast<std::size_t>(p.a)] < 0)
        depth[static_cast<std::size_t>(p.a)] = depth[static_cast<std::size_t>(p.b)] + 1;
    }
  for (int k = 0; k < 25; ++k)
    a.sigma[static_cast<std::size_t>(k)] =
        depth[static_cast<std::size_t>(k)] % 2 == 0 ? 0.008 : 0.02;
  b.sigma = a.sigma;
  ConservationConfig with_rigid;
  with_rigid.solve_every_frames = 1000;
  ConservationEstimator tree(body25(), tree_only), rigid(body25(), with_rigid);
  for (int i = 0; i < 6000; ++i) {
    tree.add(a.frame(i));
    rigid.add(b.frame(i));
  }
  const ConservationReport rt = tree.wholeRun(), rr = rigid.wholeRun();
  double worst_tree = 0.0, worst_rigid = 0.0;
  for (int k : {1, 2, 3, 4, 8, 9, 10, 11}) {
    const auto kk = static_cast<std::size_t>(k);
    worst_tree = std::max(worst_tree, std::abs(rt.sigma_m[kk] - a.sigma[kk]) / a.sigma[kk]);
    worst_rigid = std::max(worst_rigid, std::abs(rr.sigma_m[kk] - a.sigma[kk]) / a.sigma[kk]);
  }
  EXPECT_GT(worst_tree, 0.3);    // the tree's blind direction
  EXPECT_LT(worst_rigid, 0.15);  // the pelvis triangle (an odd cycle) makes it observable
}

TEST(ConservationEstimatorTest, ShortPairVarianceInvertsTheExactLengthDistribution) {
  // Monte Carlo: L = |d + e|, e ~ N(0, s² I3). For a 7 cm pair with s = 2.8 cm the first-order
  // var(L) ≈ s² is 16 % high; the inversion must land within the MC error (200k draws: the
  // variance's relative SE is sqrt(2/200000)·(kurtosis factor) < 0.5 %; allow 2 %).
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (double s : {0.005, 0.028}) {
    const Vec3 d(0.07, 0.0, 0.0);
    const int n = 200000;
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < n; ++i) {
      const double L = (d + s * Vec3(g(rng), g(rng), g(rng))).norm();
      sum += L;
      sum2 += L * L;
    }
    const double mean = sum / n, var = sum2 / n - mean * mean;
    EXPECT_NEAR(pairVarianceFromLengths(mean, var), s * s, 0.02 * s * s) << s;
  }
}

TEST(ConservationEstimatorTest, NonNegativeLeastSquaresHitsTheBound) {
  // Unconstrained optimum (-1, 2); with x >= 0 it is (0, 1.5).
  MatX A(3, 2);
  A << 1, 0, 0, 1, 1, 1;
  VecX b(3);
  b << -1, 2, 1;
  const VecX x = solveNonNegativeLeastSquares(A, b);
  EXPECT_NEAR(x(0), 0.0, 1e-12);
  EXPECT_NEAR(x(1), 1.5, 1e-12);
  // Interior optimum is the plain least-squares solution.
  b << 1, 2, 3;
  const VecX y = solveNonNegativeLeastSquares(A, b);
  EXPECT_NEAR(y(0), 1.0, 1e-12);
  EXPECT_NEAR(y(1), 2.0, 1e-12);
}

TEST(ConservationEstimatorTest, RejectsAMismatchedKeypointCount) {
  ConservationEstimator estimator(body25());
  HumanObservation coco;
  coco.reset(PoseModel::kCoco18, 18);
  EXPECT_THROW(estimator.add(coco), std::invalid_argument);
  EXPECT_THROW(estimator.typeBCovariance(25), std::out_of_range);
}

}  // namespace
}  // namespace sepmon::perception
