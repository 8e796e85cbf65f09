#pragma once
// The FCL reference engine on one block: the same draws as the fast engine (pmu_block.hpp),
// then every (link capsule, human segment) pair of every trial by fcl::distance on
// fcl::Capsuled shapes, no pruning. With RobotPerturbation::kExactFk the link capsules come
// from a forward kinematics per trial instead of the linearisation.
#include <cstdint>
#include <memory>

#include "sepmon/monitor/pmu_block.hpp"

namespace sepmon::monitor::pmu {

/// Per-thread FCL workspace (shapes, transforms, an FK state). FCL stays inside pmu_fcl.cpp.
class FclBlockEvaluator {
 public:
  explicit FclBlockEvaluator(const geometry::RobotModel& model);
  ~FclBlockEvaluator();
  FclBlockEvaluator(const FclBlockEvaluator&) = delete;
  FclBlockEvaluator& operator=(const FclBlockEvaluator&) = delete;

  /// Grows the workspace for `frame` (evaluate does too; call it first to keep the growth out
  /// of a parallel loop).
  void reserve(const PmuFrame& frame);
  /// Per-link minima of trials t0 … t0 + count − 1 into ws.link_min.
  void evaluate(const PmuFrame& frame, const std::vector<int>& links, std::uint64_t seed,
                std::uint64_t stream, std::uint64_t t0, int count, RobotPerturbation robot,
                BlockWorkspace& ws);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sepmon::monitor::pmu
