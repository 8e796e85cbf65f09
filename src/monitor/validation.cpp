#include "sepmon/monitor/validation.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "sepmon/common/error.hpp"
#include "sepmon/geometry/human_robot_distance.hpp"
#include "sepmon/io/recording.hpp"

namespace sepmon::monitor {
namespace {

// Two-sided standard normal quantile for coverage p (Acklam-free: bisection on erfc).
double normalQuantileTwoSided(double p) {
  double lo = 0.0, hi = 10.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > 1.0 - p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

// Percentile interval [p_lo, p_hi] of `v`.
void percentileInterval(const std::vector<double>& v, double p_lo, double p_hi, double out[2]) {
  out[0] = quantile(v, p_lo);
  out[1] = quantile(v, p_hi);
}

// Moving-block bootstrap of the claims' coverage and q95 (ValidationStats' *_ci).
void bootstrapIntervals(const std::vector<double>& inside, const std::vector<double>& normalised,
                        double coverage, double k, int block, ValidationStats& s) {
  const auto n = static_cast<int>(inside.size());
  const auto m = static_cast<int>(normalised.size());
  // At least five blocks, or no interval: with fewer, the resamples only repeat the run and the
  // interval collapses; a shorter block would drop the correlation; and the bootstrap of a 95th
  // percentile from a few dozen values is itself too narrow (docs/validation.md).
  // (Both series: every claim for the coverage, those with u_d > 0 for q95.)
  if (block < 1 || m < 5 * block) return;
  s.bootstrap_block = block;
  std::mt19937_64 rng(20261214);
  std::vector<double> cov(kBootstrapResamples), q95, draw;
  q95.reserve(kBootstrapResamples);
  // One resample of a series (at least five blocks long, checked above): blocks of `block`
  // consecutive values from uniform starts, to its length.
  auto resample = [&](const std::vector<double>& x, std::vector<double>& out) {
    const int len = static_cast<int>(x.size());
    std::uniform_int_distribution<int> start(0, len - block);
    out.clear();
    while (static_cast<int>(out.size()) < len) {
      const int i0 = start(rng);
      for (int i = i0; i < i0 + block && static_cast<int>(out.size()) < len; ++i)
        out.push_back(x[static_cast<std::size_t>(i)]);
    }
  };
  for (int r = 0; r < kBootstrapResamples; ++r) {
    resample(inside, draw);
    double c = 0.0;
    for (double v : draw) c += v;
    cov[static_cast<std::size_t>(r)] = c / n;
    resample(normalised, draw);
    q95.push_back(quantile(draw, coverage));
  }
  percentileInterval(cov, 0.025, 0.975, s.coverage_ci);
  percentileInterval(q95, 0.025, 0.975, s.q95_normalised_ci);
  // The discrepancy |q/k - 1| of the interval's ends; 0 when the interval holds k.
  const double a = std::fabs(s.q95_normalised_ci[0] / k - 1.0);
  const double b = std::fabs(s.q95_normalised_ci[1] / k - 1.0);
  const bool holds_k = s.q95_normalised_ci[0] <= k && k <= s.q95_normalised_ci[1];
  s.discrepancy_ci[0] = holds_k ? 0.0 : std::min(a, b);
  s.discrepancy_ci[1] = std::max(a, b);
}

}  // namespace

ValidationStats computeValidationStats(const std::vector<ValidationFrame>& frames, double coverage,
                                       int bootstrap_block) {
  ValidationStats s;
  std::vector<double> normalised, errors, inside_claims;
  long covered = 0, covered_all = 0;
  double sum_u = 0.0;
  for (const ValidationFrame& f : frames) {
    ++s.frames;
    if (f.verdict == Verdict::kUnknown) ++s.unknown;
    const bool danger = f.d_true <= f.lambda;
    if (danger) ++s.true_dangers;
    if (danger && permitsMotion(f.verdict)) ++s.missed_dangers;
    if (!danger && f.verdict == Verdict::kUnsafe) ++s.false_alarms;
    if (!f.has_interval) continue;
    ++s.with_interval;
    const bool inside = f.covered();
    if (inside) ++covered_all;
    // A frame whose evidence the monitor itself found incomplete (warm-up, a missing segment
    // near the robot, stale input) makes no claim about its interval: the coverage is that of
    // the claims.
    if (!f.evidence_complete) continue;
    ++s.with_evidence;
    if (inside) ++covered;
    inside_claims.push_back(inside ? 1.0 : 0.0);
    sum_u += 0.5 * (f.hi - f.lo);
    errors.push_back(std::fabs(f.d - f.d_true));
    if (f.u_d > 0.0) normalised.push_back(std::fabs(f.d - f.d_true) / f.u_d);
  }
  if (s.with_interval > 0)
    s.coverage_all = static_cast<double>(covered_all) / static_cast<double>(s.with_interval);
  if (s.with_evidence > 0) {
    const double n = static_cast<double>(s.with_evidence);
    s.coverage = static_cast<double>(covered) / n;
    s.coverage_band = 3.0 * std::sqrt(coverage * (1.0 - coverage) / n);
    s.mean_expanded = sum_u / n;
    s.q95_error = quantile(errors, coverage);
    s.q95_normalised = quantile(normalised, coverage);
    const double k = normalQuantileTwoSided(coverage);
    s.discrepancy = std::fabs(s.q95_normalised / k - 1.0);
    bootstrapIntervals(inside_claims, normalised, coverage, k, bootstrap_block, s);
  }
  return s;
}

ValidationResult validateRun(const io::Recording& recording, const geometry::RobotModel& model,
                             const std::vector<FrameRecord>& records, double coverage) {
  if (!recording.hasGroundTruth())
    throw InputError("the recording has no ground truth (groundtruth/)", recording.dir());
  const io::GroundTruth& gt = recording.groundTruth();
  ValidationResult result;
  result.scenario = gt.info.scenario;
  result.speed = gt.info.speed;
  const geometry::Skeleton& skeleton = geometry::Skeleton::get(recording.rig().pose_model);
  geometry::DistanceEngine capsules(model, geometry::RobotGeometry::kCapsules);
  geometry::DistanceEngine exact(model, geometry::RobotGeometry::kCollision);
  geometry::RobotState state(model);
  geometry::HumanRobotDistance distance;
  for (const FrameRecord& r : records) {
    const io::GroundTruthFrame* truth = gt.find(r.frame);
    if (truth == nullptr)
      throw InputError("no ground truth for this frame", recording.dir(), r.frame);
    if (truth->q.size() != model.nq())
      throw InputError("ground-truth joint count does not match the robot", recording.dir(),
                       r.frame, "q");
    forwardKinematics(model, state, truth->q);
    const std::vector<bool> valid(truth->keypoints.size(), true);
    const geometry::HumanCapsules human =
        geometry::buildHumanCapsules(skeleton, truth->keypoints, valid);
    ValidationFrame f;
    f.frame = r.frame;
    capsules.compute(state, human, distance);
    f.d_true = distance.distance;
    exact.compute(state, human, distance);
    f.d_true_exact = distance.distance;
    f.has_interval = r.has_distance;
    f.d = r.d;
    f.u_d = r.u_d;
    f.lo = r.lo;
    f.hi = r.hi;
    f.lambda = r.lambda;
    f.verdict = r.verdict;
    f.evidence_complete = r.evidence_complete;
    result.frames.push_back(f);
  }
  result.stats = computeValidationStats(result.frames, coverage);
  return result;
}

}  // namespace sepmon::monitor
