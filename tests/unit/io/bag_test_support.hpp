#pragma once
// Shared by the bag tests: a small synthetic two-camera recording (io::RecordingWriter) with
// random depth, per-camera times and joint states, in a per-test scratch folder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <random>
#include <string>

#include "sepmon/io/recording.hpp"

namespace sepmon::io::test {

inline std::string scratchDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/sepmon_bag_" + name + "_" +
                          std::to_string(::getpid()) + "_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline Rig smallRig(const std::string& dir) {
  std::ofstream(dir + "/arm.urdf") << "<robot name='arm'/>\n";
  Rig rig;
  rig.fps = 30.0;
  rig.robot.urdf = dir + "/arm.urdf";
  for (const char* name : {"cam_left", "cam_right"}) {
    perception::Camera c;
    c.name = name;
    c.intrinsics.width = 64;
    c.intrinsics.height = 48;
    c.intrinsics.fx = 40.5;
    c.intrinsics.fy = 40.25;
    c.intrinsics.cx = 31.5;
    c.intrinsics.cy = 23.75;
    c.T_world_camera.translate(Vec3(1.0, name[4] == 'l' ? 1.0 : -1.0, 2.0));
    rig.cameras.push_back(c);
  }
  return rig;
}

/// Random 16-bit depth (with zeros) of the camera's size.
inline cv::Mat randomDepth(const perception::Camera& cam, std::mt19937& rng) {
  cv::Mat d(cam.intrinsics.height, cam.intrinsics.width, CV_16UC1);
  std::uniform_int_distribution<int> v(0, 65535);
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c) d.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(v(rng));
  return d;
}

/// `frames` frames at the rig's rate; camera c is exposed `c * 3 ms` after the frame time;
/// frame `missing` of camera 1 has no depth (a dropout in the recording), -1 = none.
inline void writeSyntheticRecording(const std::string& dir, int frames, long missing = -1) {
  const Rig rig = smallRig(dir);
  RecordingWriter w(dir + "/rec", rig, {"j1", "j2"});
  std::mt19937 rng(7);
  for (int k = 0; k < frames; ++k) {
    FrameRecord f;
    f.frame = k;
    f.t = 0.25 + k / rig.fps;
    f.t_camera = {f.t, f.t + 0.003};
    w.addFrame(f);
    for (int c = 0; c < 2; ++c)
      if (!(c == 1 && k == missing)) w.writeDepth(k, c, randomDepth(rig.cameras[c], rng));
  }
  for (int s = 0; s <= 2 * frames + 2; ++s) {
    VecX q(2);
    q << 0.1 * s, -0.05 * s * s;
    w.addJointState(0.2 + s / (2 * rig.fps), q);
  }
}

}  // namespace sepmon::io::test
