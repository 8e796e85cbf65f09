#pragma once
// Validation of a monitor run against a simulated recording's ground truth (the paper's
// Table I): coverage of the 95 % intervals, the discrepancy between the PMU and the actual
// errors, missed dangers and false alarms (definitions in docs/validation.md).
#include <string>
#include <vector>

#include "sepmon/monitor/frame_record.hpp"

namespace sepmon::io {
class Recording;
}
namespace sepmon::geometry {
class RobotModel;
}

namespace sepmon::monitor {

/// One frame compared with the truth.
struct ValidationFrame {
  long frame = 0;
  double d_true = 0.0;        // the monitor's measurand at the true inputs (bounding capsules), m
  double d_true_exact = 0.0;  // the same with the URDF's collision geometry, m
  bool has_interval = false;
  double d = 0.0, u_d = 0.0, lo = 0.0, hi = 0.0, lambda = 0.0;
  Verdict verdict = Verdict::kUnknown;
  bool evidence_complete = false;  // the record's claim: its interval is backed by evidence

  /// d_true lies in the frame's interval (false without one).
  bool covered() const { return has_interval && d_true >= lo && d_true <= hi; }
};

struct ValidationStats {
  long frames = 0;             // records compared
  long with_interval = 0;      // of those, with a distance and interval
  long with_evidence = 0;      // of those, with complete evidence (a claim)
  double coverage = 0.0;       // fraction of with_evidence whose d_true ∈ [lo, hi]
  double coverage_all = 0.0;   // the same over every frame with an interval
  double coverage_band = 0.0;  // 3σ binomial band of `coverage` at p = coverage_target
  // The following over with_evidence, like `coverage`:
  double discrepancy = 0.0;     // |q95(|d − d_true| / u_d) / k95 − 1| (see docs/validation.md)
  double q95_normalised = 0.0;  // q95 of |d − d_true| / u_d (1.96 when u_d is right)
  double mean_expanded = 0.0;   // mean U = (hi − lo)/2, m
  double q95_error = 0.0;       // q95 of |d − d_true|, m
  // 95 % intervals of coverage, q95_normalised and discrepancy from a moving-block bootstrap
  // over the claims in frame order (blocks of bootstrap_block consecutive claims, so that
  // the correlation between neighbouring frames' errors widens them as it should). With fewer
  // than five blocks of claims there is no interval: bootstrap_block is 0, the intervals [0, 0].
  double coverage_ci[2] = {0.0, 0.0};
  double q95_normalised_ci[2] = {0.0, 0.0};
  double discrepancy_ci[2] = {0.0, 0.0};
  int bootstrap_block = 0;
  long missed_dangers = 0;  // d_true <= λ while the verdict permitted motion
  long false_alarms = 0;    // UNSAFE while d_true > λ
  long unknown = 0;
  long true_dangers = 0;  // frames with d_true <= λ
};

struct ValidationResult {
  std::string scenario, speed;
  ValidationStats stats;
  std::vector<ValidationFrame> frames;
};

/// Compares `records` with the ground truth of `recording` (which must have one). The
/// measurand is recomputed from the true keypoints and joint values with the monitor's model
/// (`model` with its bounding capsules, the recording's skeleton). Throws sepmon::InputError
/// when a record's frame is not in the recording.
ValidationResult validateRun(const io::Recording& recording, const geometry::RobotModel& model,
                             const std::vector<FrameRecord>& records, double coverage = 0.95);

/// Blocks of the moving-block bootstrap: 30 claims, one second at 30 fps. The errors of
/// neighbouring frames share the slowly changing parts (Type B window, the pose, the
/// surface offsets); a second spans their correlation (docs/validation.md).
constexpr int kBootstrapBlockFrames = 30;
constexpr int kBootstrapResamples = 1000;

/// Statistics of already compared frames (used per scenario and pooled), with the bootstrap
/// intervals (deterministic: a fixed seed; bootstrap_block 0: none).
ValidationStats computeValidationStats(const std::vector<ValidationFrame>& frames,
                                       double coverage = 0.95,
                                       int bootstrap_block = kBootstrapBlockFrames);

}  // namespace sepmon::monitor
