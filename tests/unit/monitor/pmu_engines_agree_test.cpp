// The fast engine against the FCL reference, pruning on against off, one thread against two,
// and the linearised robot against a forward kinematics per trial.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>

#include "pmu_test_support.hpp"
#include "sepmon/monitor/pmu_engine.hpp"
#include "sepmon/monitor/pmu_sampler.hpp"
#include "sepmon/uncertainty/sample_statistics.hpp"

namespace sepmon::monitor {
namespace {

using test::personInput;
using test::standingPerson;
using test::testArm;

VecX armPose() {
  VecX q(3);
  q << 0.3, -0.2, 0.4;
  return q;
}

// A person reaching towards the arm: hand extensions, forearms and trunk compete.
PmuInput reachingPerson(double sigma, double sigma_q) {
  return personInput(standingPerson(0.72, 0.15, 0.3), sigma, armPose(), sigma_q);
}

struct EngineRun {
  PmuResult result;
  std::vector<double> global;
  std::vector<std::vector<double>> links;
};

EngineRun run(const geometry::RobotModel& model, PmuOptions options, const PmuInput& in,
              std::uint64_t stream = 5) {
  options.keep_samples = true;
  PmuEngine engine(model, options);
  EngineRun r;
  engine.compute(in, 0.05, stream, r.result);
  r.global = engine.globalSamples();
  for (std::size_t l = 0; l < engine.links().size(); ++l)
    r.links.push_back(engine.linkSamples(static_cast<int>(l)));
  return r;
}

TEST(PmuEnginesAgreeTest, FastAndFclSamplesAgreeTrialByTrial) {
  const geometry::RobotModel arm = testArm();
  // A reaching person, and one standing so close that capsules overlap (negative distances).
  const PmuInput scenes[2] = {reachingPerson(0.01, 0.01),
                              personInput(standingPerson(0.5, 0.0, 0.3), 0.01, armPose(), 0.01)};
  for (const PmuInput& in : scenes) {
    PmuOptions options;
    options.trials = 600;
    const EngineRun fast = run(arm, options, in);
    options.engine = PmuEngineKind::kFcl;
    const EngineRun fcl = run(arm, options, in);
    ASSERT_EQ(fast.global.size(), 600u);
    double worst = 0.0;
    for (std::size_t t = 0; t < 600; ++t) {
      worst = std::max(worst, std::fabs(fast.global[t] - fcl.global[t]));
      for (std::size_t l = 0; l < fast.links.size(); ++l)
        worst = std::max(worst, std::fabs(fast.links[l][t] - fcl.links[l][t]));
    }
    // Same draws, same capsules: only the two closed forms' rounding differs (and FCL's
    // capsule frame, a rotation of the z axis onto the core: ~1e-16 m per metre).
    EXPECT_LT(worst, 1e-6);
    EXPECT_LT(worst, 1e-12) << "usually far better than the 1e-6 m the issue asks";
    EXPECT_EQ(fast.result.closest_link, fcl.result.closest_link);
    EXPECT_EQ(fast.result.global.nominal, fcl.result.global.nominal);
  }
  const EngineRun overlap = run(arm, PmuOptions{}, scenes[1]);
  EXPECT_LT(overlap.result.global.lo, 0.0) << "the second scene should overlap";
}

TEST(PmuEnginesAgreeTest, FastAndFclAgreeOnTheBenchmarkFramesOfTheUr10e) {
  const geometry::RobotModel ur = test::ur10e();
  for (int s = 0; s < 3; ++s) {
    const PmuInput in = test::ur10eScene(s);
    PmuOptions options;
    options.trials = 512;
    const EngineRun fast = run(ur, options, in);
    options.engine = PmuEngineKind::kFcl;
    const EngineRun fcl = run(ur, options, in);
    double worst = 0.0;
    for (std::size_t t = 0; t < fast.global.size(); ++t)
      for (std::size_t l = 0; l < fast.links.size(); ++l)
        worst = std::max(worst, std::fabs(fast.links[l][t] - fcl.links[l][t]));
    EXPECT_LT(worst, 1e-9) << "scene " << s;  // same draws: the summaries agree as closely
    EXPECT_NEAR(fast.result.global.u, fcl.result.global.u, 1e-9);
    EXPECT_NEAR(fast.result.global.lo, fcl.result.global.lo, 1e-9);
    EXPECT_NEAR(fast.result.global.hi, fcl.result.global.hi, 1e-9);
    EXPECT_GT(fast.result.global.u, 0.005) << "a frame with a real spread";
  }
}

TEST(PmuEnginesAgreeTest, FastAndFclSummariesAgreeWithinTheMonteCarloError) {
  // Independent runs (different seeds), M = 10^4: differences of u and of the interval ends
  // are MC noise of two runs, σ_diff = √2·SE, SE(u) = u√((κ−1)/4M), SE(y_p) = √(p(1−p)/M)/f.
  const geometry::RobotModel arm = testArm();
  PmuOptions options;
  options.trials = 10000;
  const PmuInput in = reachingPerson(0.01, 0.005);
  const EngineRun fast = run(arm, options, in);
  options.engine = PmuEngineKind::kFcl;
  options.seed = 99;
  const EngineRun fcl = run(arm, options, in);
  const PmuSummary& a = fast.result.global;
  const PmuSummary& b = fcl.result.global;
  const Eigen::Map<const VecX> samples(fast.global.data(), options.trials);
  const double kurtosis = uncertainty::sampleKurtosis(samples);
  const double se_u = uncertainty::standardErrorOfStandardDeviation(a.u, kurtosis, options.trials);
  EXPECT_NEAR(a.u, b.u, 4.0 * std::sqrt(2.0) * se_u);
  EXPECT_NEAR(a.mean, b.mean, 4.0 * std::sqrt(2.0) * a.u / std::sqrt(options.trials));
  // Density at the interval ends from the fast samples: a ±0.25 u window.
  auto density = [&](double y) {
    const double h = 0.25 * a.u;
    long n = 0;
    for (double d : fast.global) n += std::fabs(d - y) <= h ? 1 : 0;
    return static_cast<double>(n) / (2.0 * h * options.trials);
  };
  const double se_lo = uncertainty::standardErrorOfQuantile(0.025, density(a.lo), options.trials);
  const double se_hi = uncertainty::standardErrorOfQuantile(0.975, density(a.hi), options.trials);
  EXPECT_NEAR(a.lo, b.lo, 4.0 * std::sqrt(2.0) * se_lo);
  EXPECT_NEAR(a.hi, b.hi, 4.0 * std::sqrt(2.0) * se_hi);
  // The two runs must differ at all (else this would not test the statistics).
  EXPECT_NE(a.u, b.u);
}

TEST(PmuEnginesAgreeTest, PruningDoesNotChangeASingleSample) {
  const geometry::RobotModel arm = testArm();
  PmuOptions options;
  options.trials = 4096;
  const PmuInput in = reachingPerson(0.01, 0.005);
  options.prune = false;
  const EngineRun all = run(arm, options, in);
  EXPECT_EQ(all.result.pairs_kept, all.result.pairs_total);
  options.prune = true;
  const EngineRun pruned = run(arm, options, in);
  EXPECT_LT(pruned.result.pairs_kept, pruned.result.pairs_total);
  // Each block prunes further by branch and bound on its own draws: fewer pairs evaluated
  // than the frame keeps, the same samples.
  EXPECT_EQ(all.result.pairs_evaluated, all.result.pairs_total);
  EXPECT_LT(pruned.result.pairs_evaluated, pruned.result.pairs_kept);
  EXPECT_EQ(pruned.global, all.global);
  EXPECT_EQ(pruned.links, all.links);
  // Global-only pruning keeps only the pairs that can be the global minimum.
  options.per_link = false;
  const EngineRun global_only = run(arm, options, in);
  EXPECT_LE(global_only.result.pairs_kept_global, pruned.result.pairs_kept);
  EXPECT_EQ(global_only.result.pairs_kept, 0);
  // For the global minimum a block draws only the keypoints of the pairs its bound cannot
  // skip: fewer than the kept pairs have.
  EXPECT_LT(global_only.result.inputs_sampled_global, global_only.result.inputs_kept_global);
  EXPECT_EQ(global_only.global, all.global);
  EXPECT_TRUE(global_only.result.links.empty());
}

TEST(PmuEnginesAgreeTest, BranchAndBoundKeepsEveryTrialsMinimumAmongNearTies) {
  // Both arms stretched forward at shoulder height towards the end of a rod: the left and the
  // right hand (and forearm) are 2 mm apart in nominal distance, so with σ = 1 cm either side
  // is the minimum in many trials. The blocks skip a pair per chunk of trials only when it
  // cannot be the minimum there; skipping a minimum would change that trial's sample.
  const geometry::RobotModel rod = test::testRod(1.0, 0.04, 1.46);
  std::vector<Vec3> p = standingPerson(1.2, 0.002);
  for (int shoulder : {2, 5}) {
    p[static_cast<std::size_t>(shoulder) + 1] =
        p[static_cast<std::size_t>(shoulder)] + Vec3(-0.25, 0, 0);
    p[static_cast<std::size_t>(shoulder) + 2] =
        p[static_cast<std::size_t>(shoulder)] + Vec3(-0.5, 0, 0);
  }
  const PmuInput both = personInput(p, 0.01, VecX::Zero(0), 0.0);
  PmuOptions options;
  options.trials = 4096;
  options.link_trials = 1024;  // per-link blocks and global-only blocks
  // The tie is real: without one arm (its wrist missing) the samples change in many trials.
  const EngineRun full = run(rod, options, both);
  for (int wrist : {4, 7}) {
    PmuInput one = both;
    one.valid[static_cast<std::size_t>(wrist)] = false;
    const EngineRun without = run(rod, options, one);
    long changed = 0;
    for (std::size_t t = 0; t < full.global.size(); ++t)
      changed += without.global[t] != full.global[t] ? 1 : 0;
    EXPECT_GT(changed, options.trials / 5) << "wrist " << wrist;
  }
  const PmuInput scenes[] = {both, reachingPerson(0.01, 0.005), test::ur10eScene(0),
                             test::ur10eScene(1), test::ur10eScene(2)};
  const geometry::RobotModel arm = testArm();
  const geometry::RobotModel ur = test::ur10e();
  const geometry::RobotModel* models[] = {&rod, &arm, &ur, &ur, &ur};
  for (std::size_t s = 0; s < std::size(scenes); ++s) {
    options.prune = false;
    const EngineRun all = run(*models[s], options, scenes[s]);
    options.prune = true;
    const EngineRun pruned = run(*models[s], options, scenes[s]);
    EXPECT_EQ(pruned.global, all.global) << "scene " << s;
    EXPECT_EQ(pruned.links, all.links) << "scene " << s;
    EXPECT_LT(pruned.result.pairs_evaluated, pruned.result.pairs_kept_global) << "scene " << s;
  }
}

TEST(PmuEnginesAgreeTest, PruningSkipsTheDrawsOfFarSegments) {
  // Standing upright 0.8 m away: the head is ≥ 1 m from every link, so its keypoints (nose,
  // ears) need not be drawn; the others are drawn for the links they are near.
  const geometry::RobotModel arm = testArm();
  PmuOptions options;
  options.trials = 2048;
  const PmuInput in = personInput(standingPerson(0.8, 0.0), 0.01, VecX::Zero(3), 0.002);
  const EngineRun pruned = run(arm, options, in);
  EXPECT_LT(pruned.result.inputs_sampled, pruned.result.inputs_total);
  EXPECT_LT(pruned.result.pairs_kept, pruned.result.pairs_total);
  EXPECT_LT(pruned.result.pairs_evaluated, pruned.result.pairs_total / 2);
  options.prune = false;
  const EngineRun all = run(arm, options, in);
  EXPECT_EQ(all.result.inputs_sampled, all.result.inputs_total);
  EXPECT_EQ(pruned.global, all.global);
}

TEST(PmuEnginesAgreeTest, ResultsDoNotDependOnTheThreadCount) {
  const geometry::RobotModel arm = testArm();
  PmuOptions options;
  options.trials = 20000;
  const PmuInput in = reachingPerson(0.01, 0.005);
  EngineRun one, two;
  tbb::task_arena(1).execute([&] { one = run(arm, options, in); });
  tbb::task_arena(2).execute([&] { two = run(arm, options, in); });
  EXPECT_EQ(one.global, two.global);
  EXPECT_EQ(one.links, two.links);
  EXPECT_EQ(one.result.global.u, two.result.global.u);
  EXPECT_EQ(one.result.global.lo, two.result.global.lo);
  EXPECT_EQ(one.result.global.shortest_hi, two.result.global.shortest_hi);
  // Another stream (frame) gives other draws.
  tbb::task_arena(2).execute([&] { two = run(arm, options, in, 6); });
  EXPECT_NE(one.global, two.global);
}

TEST(PmuEnginesAgreeTest, LinearisedRobotDiffersFromPerTrialKinematicsAtSecondOrder) {
  // e(q̂ + δq) − e(q̂) − J δq = ½ Σ_ij ∂²e/∂q_i∂q_j δq_i δq_j; for revolute joints
  // ‖∂²e/∂q_i∂q_j‖ ≤ |e − o_j| ≤ R (o_j: origin of the outer joint), so per trial
  // |Δd| ≤ ½ R (Σ_j |δq_j|)² (d is 1-Lipschitz in the capsule ends). R = 0.8 m bounds the
  // distance from any capsule end of the test arm to any joint origin (reach 0.45 m
  // horizontally, 0.6 m up, capsule radii ≤ 0.08 m).
  const geometry::RobotModel arm = testArm();
  constexpr double R = 0.8;
  double rms[2] = {0.0, 0.0};
  const double sigmas[2] = {0.02, 0.04};
  for (int s = 0; s < 2; ++s) {
    PmuOptions options;
    options.trials = 1000;
    const PmuInput in = reachingPerson(0.001, sigmas[s]);
    const EngineRun linear = run(arm, options, in);
    options.engine = PmuEngineKind::kFcl;
    options.robot = RobotPerturbation::kExactFk;
    const EngineRun exact = run(arm, options, in);
    for (std::size_t t = 0; t < linear.global.size(); ++t) {
      double l1 = 0.0;
      for (int j = 0; j < 3; ++j)
        l1 += std::fabs(sigmas[s] * pmu::slotNormal(options.seed, 5, t, pmu::kJointSlot, j));
      const double diff = std::fabs(linear.global[t] - exact.global[t]);
      ASSERT_LE(diff, 0.5 * R * l1 * l1 + 1e-9) << "trial " << t;
      rms[s] += diff * diff;
    }
    rms[s] = std::sqrt(rms[s] / static_cast<double>(linear.global.size()));
  }
  // Not vacuous: the difference is there, and it grows as σ_q² (ratio 4 up to third order).
  EXPECT_GT(rms[1], 1e-5);
  EXPECT_NEAR(rms[1] / rms[0], 4.0, 0.8);
}

}  // namespace
}  // namespace sepmon::monitor
