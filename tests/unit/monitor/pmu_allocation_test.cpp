// The Monte Carlo path allocates nothing once warmed up: global operator new is counted while a
// frame runs (this file replaces it for the monitor_tests binary; it forwards to malloc).
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "../allocation_counter.hpp"
#include "pmu_test_support.hpp"
#include "sepmon/monitor/pmu_engine.hpp"

namespace sepmon::monitor {
namespace {

TEST(PmuAllocationTest, WarmedUpFramesAllocateNothingOutsideTheGuf) {
  const geometry::RobotModel ur = test::ur10e();
  for (PmuEngineKind kind : {PmuEngineKind::kFast, PmuEngineKind::kFcl}) {
    PmuOptions options;
    options.engine = kind;
    // Several blocks per frame, so both threads take some. The engine grows a workspace per
    // thread slot before each frame's parallel loop, so after one frame of each size nothing
    // is allocated whichever thread takes which block (before, a thread that took its first
    // block late allocated then: this test failed on a loaded machine).
    options.trials = kind == PmuEngineKind::kFast ? 20000 : 2048;
    options.link_trials = kind == PmuEngineKind::kFast ? 5000 : 0;
    options.guf = false;  // uncertainty::lawOfPropagation returns matrices
    PmuEngine engine(ur, options);
    PmuResult out;
    const PmuInput frames[2] = {test::ur10eScene(0), test::ur10eScene(2)};
    tbb::task_arena arena(2);
    int frame = 0;
    auto countFrames = [&](int n) {
      g_allocations = 0;
      g_counting = true;
      for (int i = 0; i < n; ++i, ++frame) engine.compute(frames[frame % 2], 0.1, frame, out);
      g_counting = false;
      return g_allocations.load();
    };
    arena.execute([&] {
      // Warm-up until three frames in a row allocate nothing (every thread that took a block
      // has its workspace, grown to the larger frame), then the steady state is measured.
      bool warm = false;
      for (int attempt = 0; attempt < 10 && !warm; ++attempt) warm = countFrames(3) == 0;
      ASSERT_TRUE(warm) << toString(kind) << ": still allocating after 30 frames";
      EXPECT_EQ(countFrames(4), 0) << toString(kind);
    });
    EXPECT_TRUE(out.has_distance);
  }
}

}  // namespace
}  // namespace sepmon::monitor
