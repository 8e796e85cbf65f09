// Shortcuts of the monitor that must not change its output, on a simulated recording (30
// learning frames, then the person walking up): every record field but the processing time is
// the same with and without the voxel grid's background mask, and on one thread or two (the
// perception and the propagation run side by side). How many points the mask skips:
// SimulatedPerceptionTest.TheBackgroundMaskLeavesTheForegroundUnchanged.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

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

constexpr long kFrames = 50;

class MonitorEquivalenceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = (std::filesystem::temp_directory_path() /
            ("sepmon_equivalence_test_" + std::to_string(::getpid())))
               .string();
    {
      sim::Simulator simulator(
          sim::loadScenario(SEPMON_SOURCE_DIR "/data/scenarios/approach_and_reach.yaml"));
      simulator.run(dir_, kFrames, true);
    }
    recording_ = std::make_unique<io::Recording>(io::Recording::open(dir_));
    const io::Rig& rig = recording_->rig();
    model_ = std::make_unique<geometry::RobotModel>(geometry::RobotModel::fromUrdfFile(
        rig.robot.urdf, geometry::PackagePath::fromEnvironment(rig.robot.package_path)));
    model_->setBasePose(rig.robot.T_world_base);
    perception::OpenPoseReaderConfig openpose;
    openpose.model = rig.pose_model;
    const RecordingSource source(*recording_, openpose);
    frames_.resize(kFrames);
    for (long f = 0; f < kFrames; ++f) source.read(static_cast<std::size_t>(f), frames_[f]);
  }
  static void TearDownTestSuite() {
    frames_.clear();
    model_.reset();
    recording_.reset();
    std::filesystem::remove_all(dir_);
  }

  static MonitorConfig config() {
    MonitorConfig c = readMonitorConfig(SEPMON_SOURCE_DIR "/data/configs/simulated_rig.yaml");
    c.pmu.trials = 2000;
    return c;
  }

  // The records of the whole recording, latency zeroed, on `threads` threads.
  static std::vector<std::string> run(const MonitorConfig& c, int threads) {
    tbb::task_arena arena(threads);
    Monitor monitor(recording_->rig(), *model_, c);
    std::vector<std::string> lines;
    FrameRecord r;
    long with_distance = 0;
    for (const FrameInput& in : frames_) {
      arena.execute([&] { monitor.process(in, r); });
      with_distance += r.mc_trials > 0;
      r.latency_ms = 0.0;
      lines.push_back(toJsonLine(r));
    }
    EXPECT_GT(with_distance, 5);  // frames with a person and a distance are compared
    return lines;
  }

  static void expectSame(const std::vector<std::string>& a, const std::vector<std::string>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t f = 0; f < a.size(); ++f) EXPECT_EQ(a[f], b[f]) << "frame " << f;
  }

  static std::string dir_;
  static std::unique_ptr<io::Recording> recording_;
  static std::unique_ptr<geometry::RobotModel> model_;
  static std::vector<FrameInput> frames_;
};

std::string MonitorEquivalenceTest::dir_;
std::unique_ptr<io::Recording> MonitorEquivalenceTest::recording_;
std::unique_ptr<geometry::RobotModel> MonitorEquivalenceTest::model_;
std::vector<FrameInput> MonitorEquivalenceTest::frames_;

TEST_F(MonitorEquivalenceTest, RecordsAreTheSameWithAndWithoutTheBackgroundMask) {
  MonitorConfig with = config();
  ASSERT_TRUE(with.mask_background_cells);  // the default
  MonitorConfig without = with;
  without.mask_background_cells = false;
  expectSame(run(with, 2), run(without, 2));
}

TEST_F(MonitorEquivalenceTest, RecordsAreTheSameWithAndWithoutTheRaySkip) {
  MonitorConfig with = config();
  ASSERT_TRUE(with.skip_masked_rays);  // the default
  MonitorConfig without = with;
  without.skip_masked_rays = false;
  expectSame(run(with, 2), run(without, 2));
}

TEST_F(MonitorEquivalenceTest, RecordsAreTheSameOnOneThreadAndOnTwo) {
  expectSame(run(config(), 1), run(config(), 2));
}

}  // namespace
}  // namespace sepmon::monitor
