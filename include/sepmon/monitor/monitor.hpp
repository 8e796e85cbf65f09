#pragma once
// The per-frame pipeline (DESIGN.md §2): perception → keypoints → Type B → PMU → λ → verdict.
// Built once per rig; process() is the per-frame call. It never throws for a bad frame: the
// frame's faults make it UNKNOWN and the record says why.
#include <memory>
#include <string>

#include "sepmon/io/rig.hpp"
#include "sepmon/monitor/frame_input.hpp"
#include "sepmon/monitor/frame_record.hpp"
#include "sepmon/monitor/monitor_config.hpp"
#include "sepmon/perception/conservation_estimator.hpp"
#include "sepmon/perception/keypoints.hpp"

namespace sepmon::geometry {
class RobotModel;
}

namespace sepmon::monitor {

struct PmuInput;

/// Per-stage wall time of the last frame (ms), for the live status and the benchmarks.
struct StageTimes {
  double perception = 0.0, keypoints = 0.0, pmu = 0.0, exact = 0.0, total = 0.0;
};

class Monitor {
 public:
  /// Throws sepmon::InputError when the rig and the robot do not fit together (e.g. a camera
  /// with unusable intrinsics) — before the first frame.
  Monitor(const io::Rig& rig, const geometry::RobotModel& model, MonitorConfig config);
  ~Monitor();
  Monitor(Monitor&&) noexcept;
  Monitor& operator=(Monitor&&) noexcept;

  /// Processes one frame into `record`.
  void process(const FrameInput& frame, FrameRecord& record);
  /// A frame that was not processed (dropped in real time, unreadable): UNKNOWN with `reason`.
  void skip(long frame, double t, const std::string& reason, FrameRecord& record);

  const StageTimes& stageTimes() const;
  /// The last processed frame's keypoints as the PMU took them (world frame, skeleton order):
  /// p (m), valid, cov = Type A + Type B (m²); for displays such as the overlay video.
  const PmuInput& keypoints() const;
  /// The last processed frame's person as observed (OpenPose or the skeleton fitter; Type A
  /// covariances) and the Type B estimate it was given, as `sepmon keypoints` writes them.
  const perception::HumanObservation& observation() const;
  /// The last frame's fused cloud (after the robot's self-filter) and its counts.
  const perception::FusedCloud& fusedCloud() const;
  const perception::ConservationReport& typeB() const;
  const MonitorConfig& config() const;
  /// Whether the static background is learned (or was loaded).
  bool backgroundReady() const;
  /// Writes the learned background as an OctoMap .bt (for octovis, or as a later run's
  /// perception.background_map). Throws std::logic_error before backgroundReady(),
  /// std::runtime_error when the file cannot be written.
  void saveBackground(const std::string& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sepmon::monitor
