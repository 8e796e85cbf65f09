// PcdSource: a small PCD sequence (fused and per-camera layouts) read frame by frame, with a
// missing and a truncated PCD file turned into that frame's fault instead of an exception.
#include "sepmon/monitor/pcd_source.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "sepmon/common/error.hpp"
#include "sepmon/io/recording.hpp"
#include "sepmon/perception/pcd_reader.hpp"

namespace sepmon::monitor {
namespace {

namespace fs = std::filesystem;
using perception::CameraFrameStatus;
using perception::PointCloud;
using perception::Vec3f;

class PcdSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("sepmon_pcd_source_test_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
    std::ofstream(root_ / "arm.urdf") << "<robot name='arm'/>\n";
    perception::Camera a;
    a.name = "left";
    a.intrinsics.width = 8;
    a.intrinsics.height = 6;
    a.intrinsics.fx = a.intrinsics.fy = 5.0;
    a.intrinsics.cx = 3.5;
    a.intrinsics.cy = 2.5;
    a.T_world_camera.translate(Vec3(1.0, 0.0, 2.0));
    perception::Camera b = a;
    b.name = "right";
    b.T_world_camera = Isometry3::Identity();
    b.T_world_camera.translate(Vec3(-1.0, 0.5, 2.0));
    rig_.cameras = {a, b};
    rig_.fps = 10.0;
    rig_.robot.urdf = (root_ / "arm.urdf").string();
  }
  void TearDown() override { fs::remove_all(root_); }

  // rig.yaml, frames.csv and joint states of `frames` frames (no depth images): the recording
  // layout a PCD sequence shares.
  std::string writeFrames(const std::string& name, int frames) {
    const std::string dir = (root_ / name).string();
    io::RecordingWriter w(dir, rig_, {"j1"});
    for (int f = 0; f <= frames; ++f) w.addJointState(f / rig_.fps, Vec3(0.1 * f, 0, 0).head<1>());
    for (long f = 0; f < frames; ++f) {
      io::FrameRecord r;
      r.frame = f;
      r.t = f / rig_.fps;
      w.addFrame(r);
    }
    return dir;
  }
  static PointCloud cloudOf(int n, float offset) {
    PointCloud c;
    for (int i = 0; i < n; ++i) c.push_back(Vec3f(offset + 0.01f * i, 0.5f, 1.0f), 0);
    return c;
  }

  fs::path root_;
  io::Rig rig_;
};

TEST_F(PcdSourceTest, ReadsTheFusedCloudJointStatesAndTimesOfEachFrame) {
  const std::string dir = writeFrames("fused", 3);
  fs::create_directories(dir + "/clouds");
  for (int f = 0; f < 3; ++f)
    perception::writePcd(dir + "/clouds/00000" + std::to_string(f) + ".pcd", cloudOf(5 + f, f),
                         perception::PcdFormat::kBinaryCompressed);
  const PcdSource source(dir, {});
  EXPECT_FALSE(source.clouds().isPerCamera());
  ASSERT_EQ(source.size(), 3u);
  FrameInput in;
  for (std::size_t i = 0; i < 3; ++i) {
    source.read(i, in);
    EXPECT_EQ(in.frame, static_cast<long>(i));
    EXPECT_DOUBLE_EQ(in.t, i / 10.0);
    ASSERT_TRUE(in.q_ok) << in.q_fault;
    EXPECT_NEAR(in.q(0), 0.1 * i, 1e-12);
    ASSERT_TRUE(in.cloud) << in.cloud_fault;
    EXPECT_TRUE(in.cloud->complete());
    ASSERT_EQ(in.cloud->cloud.size(), 5u + i);
    EXPECT_FLOAT_EQ(in.cloud->cloud.xyz[0].x(), static_cast<float>(i));  // world frame, as stored
    ASSERT_EQ(in.cameras.size(), 2u);
    EXPECT_FALSE(in.cameras[0].depth_ok);  // no depth expected: no depth fault either
    EXPECT_TRUE(in.cameras[0].depth_fault.empty());
  }
}

TEST_F(PcdSourceTest, AMissingOrTruncatedPcdFileIsThatFramesFault) {
  const std::string dir = writeFrames("bad", 3);
  fs::create_directories(dir + "/clouds");
  perception::writePcd(dir + "/clouds/000000.pcd", cloudOf(50, 0), perception::PcdFormat::kBinary);
  // Frame 1: no file. Frame 2: the binary body cut in half.
  perception::writePcd(dir + "/clouds/000002.pcd", cloudOf(50, 0), perception::PcdFormat::kBinary);
  fs::resize_file(dir + "/clouds/000002.pcd", fs::file_size(dir + "/clouds/000002.pcd") - 300);
  const PcdSource source(dir, {});
  FrameInput in;
  source.read(0, in);
  ASSERT_TRUE(in.cloud);
  EXPECT_TRUE(in.cloud->complete());
  EXPECT_TRUE(in.cloud_fault.empty());
  source.read(1, in);
  ASSERT_TRUE(in.cloud);
  EXPECT_FALSE(in.cloud->complete());  // the monitor's "missing from the frame's cloud"
  ASSERT_EQ(in.cloud->status.size(), 1u);
  EXPECT_EQ(in.cloud->status[0], CameraFrameStatus::kMissing);
  EXPECT_NO_THROW(source.read(2, in));
  EXPECT_FALSE(in.cloud);
  EXPECT_NE(in.cloud_fault.find("000002.pcd"), std::string::npos) << in.cloud_fault;
  // The joint state of the bad frame is still read: only the cloud is at fault.
  EXPECT_TRUE(in.q_ok);
}

TEST_F(PcdSourceTest, PerCameraCloudsArePlacedInTheWorldByTheRigExtrinsics) {
  const std::string dir = writeFrames("per_camera", 2);
  for (const char* cam : {"left", "right"}) fs::create_directories(dir + "/clouds/" + cam);
  const PointCloud one = cloudOf(1, 0.0f);  // (0, 0.5, 1) in each camera's frame
  perception::writePcd(dir + "/clouds/left/000000.pcd", one, perception::PcdFormat::kAscii);
  perception::writePcd(dir + "/clouds/right/000000.pcd", one, perception::PcdFormat::kAscii);
  perception::writePcd(dir + "/clouds/left/000001.pcd", one, perception::PcdFormat::kAscii);
  const PcdSource source(dir, {});
  EXPECT_TRUE(source.clouds().isPerCamera());
  FrameInput in;
  source.read(0, in);
  ASSERT_TRUE(in.cloud);
  ASSERT_EQ(in.cloud->cloud.size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    const Vec3 expected = rig_.cameras[c].T_world_camera * Vec3(0.0, 0.5, 1.0);
    EXPECT_NEAR((in.cloud->cloud.xyz[c].cast<double>() - expected).norm(), 0.0, 1e-6);
    EXPECT_EQ(in.cloud->cloud.camera[c], c);
  }
  source.read(1, in);  // the right camera's file is missing: that camera's dropout
  ASSERT_TRUE(in.cloud);
  ASSERT_EQ(in.cloud->status.size(), 2u);
  EXPECT_EQ(in.cloud->status[0], CameraFrameStatus::kOk);
  EXPECT_EQ(in.cloud->status[1], CameraFrameStatus::kMissing);
}

TEST_F(PcdSourceTest, AFolderWithoutCloudsOrFramesIsBadInput) {
  const std::string dir = writeFrames("no_clouds", 2);
  EXPECT_THROW(PcdSource(dir, {}), InputError);
  EXPECT_THROW(PcdSource((root_ / "absent").string(), {}), InputError);
}

}  // namespace
}  // namespace sepmon::monitor
