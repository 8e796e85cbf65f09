// Joint-state faults belong to the frames they reach (issue 9): a nan or inf in
// robot/joint_states.csv is kept as recorded and shows up as a non-finite q at the frames that
// use that sample, and a gap in the samples (joint states missing) is an InputError for the
// frames inside it. Neither stops the recording from opening.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "sepmon/common/error.hpp"
#include "sepmon/io/joint_states.hpp"
#include "sepmon/io/recording.hpp"

namespace sepmon::io {
namespace {

namespace fs = std::filesystem;

std::string scratch(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       ("sepmon_joint_faults_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

TEST(JointStateFaultsTest, NonFiniteValuesAreKeptAndReachOnlyTheirNeighbourhood) {
  const std::string path = scratch("nan") + "/joint_states.csv";
  std::ofstream(path) << "t,a,b\n0,0.1,0.2\n0.1,nan,0.3\n0.2,0.3,inf\n0.3,0.4,0.5\n";
  const JointStates js = JointStates::readCsv(path);
  ASSERT_EQ(js.size(), 4u);
  EXPECT_TRUE(std::isnan(js.sample(1)[0]));
  EXPECT_TRUE(std::isinf(js.sample(2)[1]));
  // Between samples 0 and 1 the nan spreads to joint a only; b interpolates 0.2 -> 0.3.
  const VecX q = js.at(0.05);
  EXPECT_TRUE(std::isnan(q[0]));
  EXPECT_DOUBLE_EQ(q[1], 0.25);
  // At the last sample (finite), nothing is left of the faults.
  EXPECT_TRUE(js.at(0.3).allFinite());
  // A non-finite time has no place on the time axis: still an error naming the line.
  std::ofstream(path) << "t,a\n0,0.1\nnan,0.2\n";
  try {
    JointStates::readCsv(path);
    FAIL() << "a nan time was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  // Writers still may not add non-finite samples (they produce the files).
  JointStates w({"a"});
  EXPECT_THROW(w.add(0.0, VecX::Constant(1, NAN)), std::invalid_argument);
}

TEST(JointStateFaultsTest, SampleGapsAndTheMedianInterval) {
  JointStates js({"a"});
  for (double t : {0.0, 0.01, 0.02, 0.03, 0.2, 0.21}) js.add(t, VecX::Constant(1, t));
  // Intervals 0.01 (x4) and 0.17: the median is 0.01 (up to the rounding of the differences).
  EXPECT_NEAR(js.medianInterval(), 0.01, 1e-12);
  EXPECT_EQ(js.sampleGap(0.02), 0.0);  // a sample time
  EXPECT_NEAR(js.sampleGap(0.015), 0.01, 1e-12);
  EXPECT_NEAR(js.sampleGap(0.1), 0.17, 1e-12);
  EXPECT_EQ(js.sampleGap(-1.0), 0.0);  // outside
  EXPECT_EQ(js.sampleGap(1.0), 0.0);
}

// A one-camera rig and 10 frames at 10 Hz whose joint states (one sample per frame) lack
// frames 4..6: frames 4, 5 and 6 fall into a 0.4 s gap, 4 median intervals wide.
TEST(JointStateFaultsTest, FramesInsideAJointStateGapAreMissingTheirJointStates) {
  const std::string dir = scratch("gap");
  fs::create_directories(dir + "/robot");
  std::ofstream(dir + "/rig.yaml")
      << "fps: 10\ncameras:\n  - {name: c, fx: 400, fy: 400, cx: 424, cy: 240, T_world_camera: "
         "{translation: [0, 0, 2], quaternion: [1, 0, 0, 0]}}\nrobot: {urdf: arm.urdf}\n";
  std::ofstream frames(dir + "/frames.csv");
  std::ofstream joints(dir + "/robot/joint_states.csv");
  frames << "frame,t\n";
  joints << "t,j\n";
  for (int i = 0; i < 10; ++i) {
    frames << i << "," << i * 0.1 << "\n";
    if (i < 4 || i > 6) joints << i * 0.1 << "," << i << "\n";
  }
  frames.close();
  joints.close();
  const Recording rec = Recording::open(dir);
  VecX q;
  for (std::size_t i = 0; i < 10; ++i) {
    if (i >= 4 && i <= 6) {
      try {
        rec.jointState(i, q);
        ADD_FAILURE() << "frame " << i << " inside the gap got a joint state";
      } catch (const InputError& e) {
        EXPECT_EQ(e.frame(), static_cast<long>(i));
        EXPECT_NE(std::string(e.what()).find("joint states missing"), std::string::npos)
            << e.what();
      }
    } else {
      ASSERT_NO_THROW(rec.jointState(i, q)) << "frame " << i;
      EXPECT_DOUBLE_EQ(q[0], static_cast<double>(i));
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sepmon::io
