#pragma once
// Type B keypoint uncertainty from a conservation property (DESIGN.md §6): a bone's length is
// constant, so the spread of its measured length is the tracking uncertainty of the segment,
// u_s = std(L_s). Part of that spread is what the keypoints' Type A covariances predict along
// the bone, u_A² = mean over the window of uᵀ(Σ_a + Σ_b)u; Type B is the rest. With independent
// isotropic extra errors var(L_s) − u_A² = σ_a² + σ_b², and the per-keypoint σ² are solved from
// all segments by non-negative least squares.
#include <utility>
#include <vector>

#include "sepmon/common/types.hpp"
#include "sepmon/geometry/body_model.hpp"
#include "sepmon/perception/keypoints.hpp"
#include "sepmon/perception/ray_length_constraint.hpp"

namespace sepmon::perception {

struct ConservationConfig {
  int window_frames = 300;  // sliding window (10 s at 30 fps)
  int warmup_frames = 90;   // samples a segment needs before its estimate is reliable
  // A length with |L - median| > outlier_mad_k · sqrt((1.4826 · MAD)² + u_A²) is an outlier
  // for that segment (a wrong detection) and is not used (MAD of the window, u_A² the
  // sample's own Type A length variance); gating starts once the window has
  // min_gate_samples. The median and MAD are refreshed every gate_refresh_frames samples.
  // (With 60 samples the MAD's own relative error is ≈ 15 %, so a 4.5 gate still sits ≥ 3.8 σ.)
  double outlier_mad_k = 4.5;
  int min_gate_samples = 60;
  int gate_refresh_frames = 10;
  // A jump: the median of the last jump_frames lengths (outliers included) differs from the
  // window median by more than max(jump_min_m, jump_k · its standard error 1.2533·σ_L/√m).
  // The segment is flagged and its window restarts at the new length (warm-up again).
  int jump_frames = 10;
  double jump_min_m = 0.02;
  double jump_k = 6.0;
  // Weak prior: every keypoint's σ² is pulled toward the common level m = mean over pairs of
  // s²_p / 2 with weight prior_weight relative to the mean weight of a pair equation. It only
  // decides what the data cannot: for a tree (one equation fewer than unknowns) the
  // alternating component (+t on even-depth keypoints, -t on odd-depth ones), which it sets
  // to the value closest to equal σ² — see docs/keypoints.md.
  double prior_weight = 1e-3;
  // Also use keypoint pairs on one rigid bone (pelvis: MidHip/hips; skull: nose, eyes, ears,
  // head top; heel–ankle). They close odd cycles, which makes every σ² observable.
  bool use_rigid_pairs = true;
  int solve_every_frames = 1;  // the window's σ solve runs every this many frames
  std::vector<std::pair<int, int>> extra_pairs;  // more constant-distance pairs (keypoints)
};

/// One constant-distance pair: a bone segment (segment >= 0) or a rigid pair (segment = -1).
struct LengthPair {
  int a = -1, b = -1;
  int segment = -1;  // index into skeleton.segments(), -1 for a rigid pair
};

struct SegmentUncertainty {
  int pair = -1;     // index into ConservationEstimator::pairs()
  int segment = -1;  // skeleton segment, -1 for a rigid pair
  int samples = 0;   // inlier lengths in the estimate
  double mean_length_m = 0.0;
  double u_m = 0.0;         // std of the measured length
  double u_rel = 0.0;       // u_m / mean_length_m
  double u_type_a_m = 0.0;  // the part of u_m the Type A covariances predict (along the bone)
  double u_excess_m = 0.0;  // the spread beyond each length's own Type A (what Type B models)
  bool reliable = false;    // samples >= warmup_frames
  bool jump = false;        // the length jumped (within the window; ever for the run)
  int outliers = 0;         // rejected lengths
};

struct ConservationReport {
  std::vector<SegmentUncertainty> pairs;  // one per ConservationEstimator::pairs()
  std::vector<double> sigma_m;            // per keypoint Type B σ (m, per axis): the error
                                          // beyond Type A; 0 where unknown or none
  std::vector<bool> sigma_known;          // the keypoint is on a pair with data
  std::vector<bool> sigma_reliable;       // ... and on a pair past its warm-up
  bool reliable = false;                  // every pair with data is past its warm-up
  int frames = 0;                         // frames added
};

/// Non-negative least squares min |A x - b|² s.t. x >= 0 (Lawson–Hanson active set).
VecX solveNonNegativeLeastSquares(const MatX& A, const VecX& b);

/// The per-pair variance s² = σ_a² + σ_b² (per axis) of two keypoints whose distance has
/// sample mean `mean_length` and variance `var_length`, inverting the exact length
/// distribution of an isotropic Gaussian difference vector (noncentral chi, 3 dof): for
/// short pairs var(L) ≈ s² + s⁴/L² exceeds s² noticeably.
double pairVarianceFromLengths(double mean_length, double var_length);

/// Type A and Type B together, as the monitor combines them: Σ = Σ_A + σ_B²·I. σ_B is already
/// the excess over what Type A explains (the estimator subtracts Type A along each bone), so
/// the two add.
Mat3 combinedCovariance(const Mat3& cov_type_a, double sigma_type_b_m);

/// The covariance the monitor propagates for keypoint k: combinedCovariance with the report's
/// σ_B where the keypoint is on a pair with data (sigma_known), else Type A alone. (Whether
/// the estimate is reliable yet is the monitor's evidence check, not this.)
Mat3 propagatedCovariance(const Mat3& cov_type_a, const ConservationReport& report, int k);

/// Sliding-window and whole-run conservation estimates. add() once per frame: the length
/// statistics reuse their buffers; the small σ solve (pairs × keypoints) runs every frame, so
/// window() is current after each add().
class ConservationEstimator {
 public:
  explicit ConservationEstimator(const geometry::Skeleton& skeleton,
                                 ConservationConfig config = {});
  ~ConservationEstimator();
  ConservationEstimator(const ConservationEstimator&);
  ConservationEstimator& operator=(const ConservationEstimator&);
  ConservationEstimator(ConservationEstimator&&) noexcept;
  ConservationEstimator& operator=(ConservationEstimator&&) noexcept;

  /// Adds one frame's keypoints (invalid keypoints skip their pairs, and so do the pairs
  /// whose known length placed one end, HumanObservation::anchors: that length is the
  /// prior's, not a measurement). Throws
  /// std::invalid_argument when the keypoint count does not match the skeleton.
  void add(const HumanObservation& observation);
  /// The estimate over the sliding window.
  const ConservationReport& window() const { return window_; }
  /// The estimate over the whole run: all inliers; jumps split the run into levels whose
  /// within-level variances are pooled.
  ConservationReport wholeRun() const;
  /// Type B covariance σ_k² I of keypoint k from the window estimate.
  Mat3 typeBCovariance(int k) const;
  /// The window's reliable pairs (past the warm-up, no jump) as known lengths: the inlier
  /// mean and the spread of the measured lengths (at least min_sigma_m). Reuses `out`.
  void knownLengths(std::vector<KnownLength>& out, double min_sigma_m = 0.005) const;

  const std::vector<LengthPair>& pairs() const { return pairs_; }
  const ConservationConfig& config() const { return config_; }

 private:
  struct PairState;
  // mean, var: the pairs' length statistics; type_a: their mean along-bone Type A variance.
  void solve(ConservationReport& report, const std::vector<double>& mean,
             const std::vector<double>& var, const std::vector<double>& type_a,
             const std::vector<int>& n, const std::vector<double>* excess = nullptr) const;

  geometry::Skeleton skeleton_;
  ConservationConfig config_;
  std::vector<LengthPair> pairs_;
  std::vector<PairState> state_;
  ConservationReport window_;
  int frames_ = 0;
  // Workspace.
  std::vector<double> scratch_, scratch_b_, scratch_c_;
  std::vector<double> mean_, var_, type_a_, excess_;
  std::vector<int> count_;
};

}  // namespace sepmon::perception
