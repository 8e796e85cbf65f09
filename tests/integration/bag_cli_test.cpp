// End to end on RealSense bags: a simulated recording written as one lz4 bag per camera;
// `sepmon monitor` on the bags gives the same records as `sepmon convert` then `sepmon monitor`
// on the converted recording, and as on the original recording without its OpenPose files
// (same seed).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_support.hpp"
#include "sepmon/io/realsense_bag.hpp"
#include "sepmon/io/recording.hpp"
#include "sepmon/monitor/frame_record.hpp"
#include "sepmon/sim/scenario.hpp"
#include "sepmon/sim/simulator.hpp"

namespace fs = std::filesystem;
using sepmon::monitor::FrameRecord;

namespace {

constexpr long kFrames = 6;

class BagCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(sepmon::test::freshProcessDir("sepmon_bag_cli"));
    sepmon::sim::Simulator simulator(
        sepmon::sim::loadScenario(SEPMON_SOURCE_DIR "/data/scenarios/approach_and_reach.yaml"));
    simulator.run(*dir_ + "/rec", kFrames, true);
    const sepmon::io::Recording rec = sepmon::io::Recording::open(*dir_ + "/rec");
    for (int c = 0; c < 2; ++c)
      sepmon::io::writeRealSenseBag(rec, c, *dir_ + "/cam" + std::to_string(c) + ".bag",
                                    sepmon::io::BagCompression::kLz4);
  }
  static void TearDownTestSuite() {
    if (!std::getenv("SEPMON_KEEP")) fs::remove_all(*dir_);
    delete dir_;
  }
  static int run(const std::string& args) {
    return sepmon::test::runSepmon(args, *dir_ + "/out.txt");
  }
  static std::string bagArgs() {
    return *dir_ + "/cam0.bag " + *dir_ + "/cam1.bag --rig " + *dir_ + "/rec/rig.yaml --joints " +
           *dir_ + "/rec/robot/joint_states.csv";
  }
  static std::string* dir_;
};
std::string* BagCliTest::dir_ = nullptr;

void expectSameRecords(const std::vector<FrameRecord>& a, const std::vector<FrameRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].frame, b[i].frame);
    EXPECT_EQ(a[i].verdict, b[i].verdict) << "frame " << i;
    EXPECT_EQ(a[i].reason, b[i].reason) << "frame " << i;
    EXPECT_EQ(a[i].has_distance, b[i].has_distance) << "frame " << i;
    // Same inputs and seed: the same numbers (the frame time differs by < 1 ns, ROS time).
    if (a[i].has_distance && b[i].has_distance) {
      EXPECT_NEAR(a[i].d, b[i].d, 1e-9) << "frame " << i;
      EXPECT_NEAR(a[i].hi, b[i].hi, 1e-9) << "frame " << i;
    }
    EXPECT_NEAR(a[i].t, b[i].t, 1e-9);
  }
}

TEST_F(BagCliTest, MonitorOnBagsEqualsConvertThenMonitor) {
  const std::string conv = *dir_ + "/converted";
  ASSERT_EQ(run("convert " + bagArgs() + " --out " + conv), 0)
      << sepmon::test::readText(*dir_ + "/out.txt");
  EXPECT_NE(sepmon::test::readText(*dir_ + "/out.txt").find("converted 6 frames"),
            std::string::npos);
  const std::string common = " --trials 2000 --seed 5 --quiet --out ";
  ASSERT_EQ(run("monitor " + bagArgs() + common + *dir_ + "/bags.jsonl"), 0)
      << sepmon::test::readText(*dir_ + "/out.txt");
  ASSERT_EQ(run("monitor " + conv + common + *dir_ + "/conv.jsonl"), 0)
      << sepmon::test::readText(*dir_ + "/out.txt");
  // The original recording without its OpenPose files (a bag has depth, not detections).
  const std::string depth_only = *dir_ + "/rec_depth_only";
  fs::remove_all(depth_only);
  fs::copy(*dir_ + "/rec", depth_only, fs::copy_options::recursive);
  fs::remove_all(depth_only + "/keypoints3d");
  for (const auto& cam : fs::directory_iterator(depth_only + "/cameras"))
    fs::remove_all(cam.path() / "openpose");
  ASSERT_EQ(run("monitor " + depth_only + common + *dir_ + "/rec.jsonl"), 0)
      << sepmon::test::readText(*dir_ + "/out.txt");
  const auto bags = sepmon::monitor::readFrameRecords(*dir_ + "/bags.jsonl");
  ASSERT_EQ(bags.size(), static_cast<std::size_t>(kFrames));
  expectSameRecords(bags, sepmon::monitor::readFrameRecords(*dir_ + "/conv.jsonl"));
  expectSameRecords(bags, sepmon::monitor::readFrameRecords(*dir_ + "/rec.jsonl"));
}

TEST_F(BagCliTest, BadBagInputIsExitCode2NamingTheProblem) {
  // No rig for bag input.
  EXPECT_EQ(run("monitor " + *dir_ + "/cam0.bag " + *dir_ + "/cam1.bag --quiet"), 2);
  EXPECT_NE(sepmon::test::readText(*dir_ + "/out.txt").find("--rig"), std::string::npos);
  // One bag for a two-camera rig.
  EXPECT_EQ(run("monitor " + *dir_ + "/cam0.bag --rig " + *dir_ + "/rec/rig.yaml --quiet"), 2);
  EXPECT_NE(sepmon::test::readText(*dir_ + "/out.txt").find("1 bag(s) given for the 2 cameras"),
            std::string::npos);
  // A truncated bag names the file.
  const std::string cut = *dir_ + "/cut.bag";
  {
    std::ifstream in(*dir_ + "/cam1.bag", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  EXPECT_EQ(run("convert " + *dir_ + "/cam0.bag " + cut + " --rig " + *dir_ +
                "/rec/rig.yaml --out " + *dir_ + "/never"),
            2);
  const std::string err = sepmon::test::readText(*dir_ + "/out.txt");
  EXPECT_NE(err.find(cut), std::string::npos) << err;
  EXPECT_NE(err.find("truncated"), std::string::npos) << err;
}

}  // namespace
