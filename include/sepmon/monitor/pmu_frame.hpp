#pragma once
// One frame of the PMU distance model, shared by the fast and the FCL engine: the keypoint
// inputs with their covariance factors, the present human segments, the robot's link capsules
// linearised about q̂, every (link capsule, segment) pair with its nominal distance, and the
// pruning decision (docs/pmu.md §Pruning).
#include <cstdint>
#include <vector>

#include "sepmon/common/types.hpp"
#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/geometry/shapes.hpp"
#include "sepmon/monitor/pmu_engine.hpp"
#include "sepmon/monitor/pmu_sampler.hpp"

namespace sepmon::monitor::pmu {

/// A keypoint used by a present segment: p = mean + factor·z, z ~ N(0, I₃).
struct KeypointTerm {
  int keypoint = -1;           // skeleton keypoint index = its random slot
  Vec3 mean = Vec3::Zero();    // world, m
  Mat3 factor = Mat3::Zero();  // L with Σ = L·Lᵀ (Cholesky, or V·√Λ when singular)
  double spread = 0.0;         // ‖L‖₂ = √λ_max(Σ): displacement per unit ‖z‖, m
  bool constant() const { return spread == 0.0; }
  /// Largest displacement any draw can give it: spread·kKeypointRadius, m.
  double hardReach() const { return spread * kKeypointRadius; }
};

/// A present human segment (both keypoints valid).
struct HumanTerm {
  int segment = -1;           // skeleton segment index
  int a = -1, b = -1;         // KeypointTerm indices of its ends
  double radius = 0.0;        // m
  double extension = 0.0;     // m; > 0: the capsule runs from b onward along a→b
  geometry::Capsule nominal;  // at the keypoint estimates
};

/// One bounding capsule of a collision link, endpoints e(q̂ + δq) ≈ e(q̂) + J_e·δq with
/// δq = σ_q ∘ z_q: stored as G_e = J_e·diag(σ_q) (row-major 3 × nq).
struct RobotTerm {
  using Gain = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;
  int link = -1;     // index into the collision links (result order)
  int capsule = -1;  // index in Link::bounding_capsules
  double radius = 0.0;
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();  // world endpoints at q̂
  Gain Ga, Gb;
  double spread = 0.0;  // max(‖G_a‖₂, ‖G_b‖₂): endpoint displacement per unit ‖z_q‖, m
};

struct PairTerm {
  int robot = -1;        // RobotTerm index
  int human = -1;        // HumanTerm index
  double nominal = 0.0;  // signed distance at the estimates, m
};

/// What a pruned block may evaluate and draw (docs/pmu.md §3).
struct Selection {
  std::vector<unsigned char> pair_kept;      // [p]: may be its group's minimum in some trial
  std::vector<unsigned char> keypoint_kept;  // [t]: a kept pair's end (constants: never)
  int pairs_kept = 0;
  int keypoints_kept = 0;
  bool per_link = true;  // exact per link (groups: the links' pairs) or globally (all pairs)
  bool pruned = false;   // pruning enabled: blocks may prune further with their own reach
};

/// Settings of the exact pruning.
struct PruneSettings {
  bool enabled = true;
};

/// A pruned pair must clear the threshold by this much (m): covers rounding in the nominal and
/// kernel distances, so the kept pairs' minimum is the exact minimum bit for bit.
inline constexpr double kPruneMargin = 1e-9;

struct PmuFrame;

/// Largest change of pair p's distance when its keypoints a, b move by at most reach_a,
/// reach_b and the link capsule's ends by at most reach_robot (the capsule distance is
/// 1-Lipschitz in the end points; a hand extension's end moves by at most
/// reach_b + ext·min(2, 2·(reach_a + reach_b)/|p̂_b − p̂_a|)).
double pairReach(const PmuFrame& frame, const PairTerm& p, double reach_a, double reach_b,
                 double reach_robot);
/// The human capsule's part of pairReach: its ends' largest displacement for keypoint reaches
/// reach_a, reach_b (pairReach = reach_robot + humanReach).
double humanReach(const PmuFrame& frame, const HumanTerm& h, double reach_a, double reach_b);

struct PmuFrame {
  std::vector<KeypointTerm> keypoints;
  std::vector<HumanTerm> humans;
  std::vector<RobotTerm> robots;  // grouped by link, in link order
  std::vector<PairTerm> pairs;    // link i's pairs: [link_pairs[i], link_pairs[i + 1])
  std::vector<int> link_pairs;
  std::vector<int> by_nominal;  // pair indices by increasing nominal distance (index on ties)
  int links = 0;                // collision links
  int nq = 0;
  bool joints_drawn = false;  // some σ_q > 0: nq normals per trial
  VecX q;                     // q̂
  VecX sigma_q;               // size nq (zeros when exact)
  double joint_bound = 0.0;   // largest ‖z_q‖ of a draw: kNormalDrawBound·√nq (0: no draws)
  Selection per_link;         // every link's minimum exact (per-link and global samples)
  Selection global;           // only the global minimum exact
  std::uint64_t stamp = 0;    // changes with every build (workspaces cache per frame)
  int closest_pair = -1;      // nominal minimum (first on ties), -1 without humans
};

/// Builds PmuFrames for one robot. Holds the FK workspaces; reuses every buffer.
class PmuFrameBuilder {
 public:
  /// Throws std::invalid_argument when a collision link has no bounding capsules.
  explicit PmuFrameBuilder(const geometry::RobotModel& model);

  /// Validates `input` (sizes, finite values, symmetric PSD covariances: std::invalid_argument
  /// naming the keypoint or field), linearises the robot at q̂ and decides the pruning.
  void build(const PmuInput& input, const PruneSettings& prune, PmuFrame& frame);

  const geometry::RobotModel& model() const { return *model_; }
  const std::vector<int>& links() const { return links_; }

 private:
  void linearise(PmuFrame& frame);
  void select(const PruneSettings& settings, bool per_link, PmuFrame& frame,
              Selection& selection) const;

  const geometry::RobotModel* model_;
  std::vector<int> links_;  // model.collisionLinks()
  geometry::RobotState state_, state_plus_, state_minus_;
  VecX q_step_;
  std::vector<int> term_of_;  // keypoint → KeypointTerm index (-1: not used)
};

}  // namespace sepmon::monitor::pmu
