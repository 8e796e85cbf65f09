// The voxel grid's background mask in the whole monitor: on a simulated recording the records
// are the same with and without it (every field but the processing time). How many points it
// skips: SimulatedPerceptionTest.TheBackgroundMaskLeavesTheForegroundUnchanged.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>

#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/io/recording.hpp"
#include "sepmon/monitor/frame_record.hpp"
#include "sepmon/monitor/monitor.hpp"
#include "sepmon/monitor/monitor_config.hpp"
#include "sepmon/monitor/recording_source.hpp"
#include "sepmon/sim/scenario.hpp"
#include "sepmon/sim/simulator.hpp"

namespace sepmon::monitor {
namespace {

constexpr long kFrames = 50;  // 30 learning frames, then the person walking up

TEST(BackgroundMaskMonitorTest, RecordsAreTheSameWithAndWithoutTheMask) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("sepmon_mask_test_" + std::to_string(::getpid())))
          .string();
  {
    sim::Simulator simulator(
        sim::loadScenario(SEPMON_SOURCE_DIR "/data/scenarios/approach_and_reach.yaml"));
    simulator.run(dir, kFrames, true);
  }
  const io::Recording recording = io::Recording::open(dir);
  const io::Rig& rig = recording.rig();
  geometry::RobotModel model = geometry::RobotModel::fromUrdfFile(
      rig.robot.urdf, geometry::PackagePath::fromEnvironment(rig.robot.package_path));
  model.setBasePose(rig.robot.T_world_base);
  perception::OpenPoseReaderConfig openpose;
  openpose.model = rig.pose_model;
  const RecordingSource source(recording, openpose);

  MonitorConfig config = readMonitorConfig(SEPMON_SOURCE_DIR "/data/configs/simulated_rig.yaml");
  config.pmu.trials = 2000;
  MonitorConfig baseline = config;
  baseline.mask_background_cells = false;
  ASSERT_TRUE(config.mask_background_cells);  // the default
  Monitor with(rig, model, config), without(rig, model, baseline);
  FrameInput in;
  FrameRecord a, b;
  long compared = 0, with_distance = 0;
  for (long f = 0; f < kFrames; ++f) {
    source.read(static_cast<std::size_t>(f), in);
    with.process(in, a);
    without.process(in, b);
    a.latency_ms = b.latency_ms = 0.0;
    EXPECT_EQ(toJsonLine(a), toJsonLine(b)) << "frame " << f;
    ++compared;
    with_distance += a.mc_trials > 0;
  }
  EXPECT_EQ(compared, kFrames);
  EXPECT_GT(with_distance, 5);  // frames with a person and a distance were compared
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sepmon::monitor
