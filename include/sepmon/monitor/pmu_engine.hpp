#pragma once
// Propagated measurement uncertainty (PMU) of the human–robot distance by the Monte Carlo
// method (JCGM 101:2008), with two engines evaluating the same model (docs/pmu.md):
//   d = min over robot links ℓ, link capsules c ∈ ℓ and human segments s of
//       dist(C_c(q), C_s(p_a, p_b)),
// C_s the capsule of segment s between its keypoints, C_c the link's bounding capsules at
// FK(q) (linearised in q about q̂). Inputs: keypoints p_k ~ N(p̂_k, Σ_k) (independent), joint
// values q ~ N(q̂, diag σ_q²).
//   kFast: closed-form capsule distances over structure-of-arrays blocks of trials (SIMD),
//          exact pruning of pairs that cannot be a minimum, sampling only the inputs that
//          matter; oneTBB over blocks.
//   kFcl:  the reference — the same draws, every pair by fcl::distance on fcl::Capsuled.
// Both give bit-identical draws per trial for a (seed, stream): results do not depend on the
// thread count.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sepmon/common/types.hpp"
#include "sepmon/geometry/body_model.hpp"
#include "sepmon/geometry/robot_model.hpp"

namespace sepmon::monitor {

enum class PmuEngineKind { kFast, kFcl };
const char* toString(PmuEngineKind kind);
/// "fast" or "fcl"; throws std::invalid_argument otherwise.
PmuEngineKind pmuEngineFromString(const std::string& name);

/// How a trial's joint perturbation δq moves the link capsules.
enum class RobotPerturbation {
  kLinearised,  // endpoints e(q̂) + J_e δq (J_e by central differences of the FK, per frame)
  kExactFk,     // forward kinematics per trial (kFcl only: the check of the linearisation)
};

/// One frame's inputs.
struct PmuInput {
  const geometry::Skeleton* skeleton = nullptr;
  std::vector<Vec3> p;      // keypoint estimates p̂_k, world frame, m (skeleton order)
  std::vector<Mat3> cov;    // their covariances Σ_k, world frame, m² (symmetric, PSD)
  std::vector<bool> valid;  // false: keypoint missing (its segments are absent)
  VecX q;                   // joint values q̂ (rad or m, RobotModel q order)
  VecX sigma_q;             // standard uncertainties of q (size nq), or empty: exact q
};

struct PmuOptions {
  long trials = 100000;    // M
  double coverage = 0.95;  // p of the coverage intervals
  std::uint64_t seed = 1;
  PmuEngineKind engine = PmuEngineKind::kFast;
  bool prune = true;     // kFast: skip pairs that cannot be a minimum (exact, see docs)
  bool per_link = true;  // also d_ℓ per link (else only the global minimum)
  /// Trials for the per-link summaries: the first min(link_trials, M) of the M (0: all M). The
  /// global minimum always uses all M; the other trials prune for the global minimum only, which
  /// draws far fewer inputs (docs/pmu.md §Performance).
  long link_trials = 0;
  bool guf = true;            // law of propagation beside the MCM
  int guf_ndig = 2;           // significant digits of the JCGM 101 §8 validation
  bool keep_samples = false;  // keep per-trial samples in trial order (tests, plots)
  RobotPerturbation robot = RobotPerturbation::kLinearised;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// Summary of the samples of one output (global minimum or one link's minimum).
struct PmuSummary {
  double nominal = 0.0;       // d at the input estimates, m
  double mean = 0.0;          // MCM estimate, m
  double u = 0.0;             // standard uncertainty (sample standard deviation), m
  double lo = 0.0, hi = 0.0;  // probabilistically symmetric interval, m
  double shortest_lo = 0.0, shortest_hi = 0.0;  // shortest interval, m
  double p_violation = 0.0;                     // P(d ≤ λ)
  long violations = 0;                          // samples with d ≤ λ
  bool p_from_tail = false;  // p_violation is the Gaussian tail Φ((λ − mean)/u): < 10 samples
};

/// First-order law of propagation (GUM 5.1.2) of the global minimum at the input estimates.
struct PmuGuf {
  double u = 0.0;
  double lo = 0.0, hi = 0.0;  // nominal ± k_p·u
  bool validated = false;     // JCGM 101 §8 against the MCM symmetric interval, ndig digits
  double delta = 0.0, d_low = 0.0, d_high = 0.0;  // §8 tolerance and end differences, m
};

struct PmuResult {
  bool has_distance = false;  // false: no human segment present (nothing else is set)
  PmuSummary global;
  std::vector<PmuSummary> links;  // one per collision link (engine.links() order) if per_link
  int closest_link = -1;          // index into links() of the nominal minimum
  int closest_segment = -1;       // skeleton segment index of the nominal minimum
  Vec3 p_robot = Vec3::Zero();    // nominal witness points (world): on the link capsule
  Vec3 p_human = Vec3::Zero();    // and on the human capsule
  double lambda = 0.0;
  long trials = 0;              // M, for the global minimum
  long link_trials = 0;         // for the per-link summaries (0 without per_link)
  int pairs_total = 0;          // (link capsule, human segment) pairs
  int pairs_kept = 0;           // evaluated per trial in the trials with per-link minima
  int pairs_kept_global = 0;    // in the trials with the global minimum only
  int inputs_total = 0;         // scalar inputs of the present segments (3 per keypoint + σ_q > 0)
  int inputs_kept = 0;          // of the kept pairs (may be drawn) in the trials with per-link
  int inputs_kept_global = 0;   // minima, and in the others
  double inputs_sampled = 0.0;  // drawn per trial (mean) in the blocks with per-link minima
  double inputs_sampled_global = 0.0;  // in the others (0: there are none)
  double pairs_evaluated = 0.0;        // pair distances evaluated per trial (after the blocks'
                                       // branch and bound; fast engine)
  PmuGuf guf;
};

/// The Monte Carlo PMU engine. Build once per robot model; compute() is the per-frame call
/// and allocates nothing in its Monte Carlo path after the first frames (the engine owns its
/// workspace; the GUF step allocates a few small matrices). Parallel over blocks of trials in
/// the calling thread's oneTBB arena; results identical for any thread count. One compute()
/// at a time per engine (use one engine per concurrent caller).
class PmuEngine {
 public:
  /// Throws std::invalid_argument on bad options, or a collision link without bounding
  /// capsules. Keeps a reference to `model`.
  PmuEngine(const geometry::RobotModel& model, PmuOptions options = {});
  ~PmuEngine();
  PmuEngine(PmuEngine&&) noexcept;
  PmuEngine& operator=(PmuEngine&&) noexcept;

  /// The PMU for one frame. `lambda` (m) is the threshold of P(d ≤ λ); `stream` (normally the
  /// frame index) selects the random stream, so frames are independent and reproducible.
  /// Throws std::invalid_argument on inputs of the wrong size, non-finite values or a
  /// covariance that is not symmetric positive semi-definite (naming the keypoint).
  void compute(const PmuInput& input, double lambda, std::uint64_t stream, PmuResult& out);

  const PmuOptions& options() const;
  /// Collision links (model link indices) in result order.
  const std::vector<int>& links() const;
  /// Per-trial samples of the last compute(), in trial order; empty unless keep_samples.
  /// Link samples hold the first link_trials trials.
  const std::vector<double>& globalSamples() const;
  const std::vector<double>& linkSamples(int i) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sepmon::monitor
