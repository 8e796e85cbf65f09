// Alignment of two cameras: offset clocks and dropped frames pair exactly as documented
// (docs/formats.md, ## RealSense bag input).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "bag_test_support.hpp"
#include "sepmon/io/bag_alignment.hpp"
#include "sepmon/io/realsense_bag.hpp"
#include "sepmon/monitor/bag_source.hpp"

namespace sepmon::io {
namespace {

constexpr double kPeriod = 1.0 / 30.0;

TEST(BagAlignment, ReferenceGapsAreFilledAndEachFrameIsUsedOnce) {
  // Reference: frames 0..7 with frame 3 dropped; camera 1: 4 ms later, frame 5 dropped, and an
  // extra frame 14 ms after its frame 6 (nearer to frame 6 than to 7: it must not serve 7).
  std::vector<double> ref, other;
  for (int k = 0; k < 8; ++k) {
    if (k != 3) ref.push_back(k * kPeriod);
    if (k != 5) other.push_back(k * kPeriod + 0.004);
    if (k == 6) other.push_back(k * kPeriod + 0.014);
  }
  const auto frames = alignCameraTimes({ref, other}, kPeriod, 0.5 * kPeriod);
  ASSERT_EQ(frames.size(), 8u);  // the dropped reference frame 3 is put back
  EXPECT_NEAR(frames[3].t, 3 * kPeriod, 1e-12);
  const std::vector<long> expected_ref = {0, 1, 2, -1, 3, 4, 5, 6};
  // other's indices: k=0..4 -> 0..4, k=5 dropped, k=6 -> 5 (4 ms beats 14 ms), 7 -> 7.
  const std::vector<long> expected_other = {0, 1, 2, 3, 4, -1, 5, 7};
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].source[0], expected_ref[k]) << "frame " << k;
    EXPECT_EQ(frames[k].source[1], expected_other[k]) << "frame " << k;
  }
}

TEST(BagAlignment, FramesOutsideTheToleranceAreDropouts) {
  const std::vector<double> ref = {0.0, kPeriod, 2 * kPeriod};
  const std::vector<double> other = {0.010, kPeriod + 0.020, 2 * kPeriod - 0.002};
  // 10 ms and 2 ms are within the default 16.7 ms, 20 ms is not; a 5 ms tolerance keeps 2 ms.
  auto frames = alignCameraTimes({ref, other}, kPeriod, 0.5 * kPeriod);
  EXPECT_EQ(frames[0].source[1], 0);
  EXPECT_EQ(frames[1].source[1], -1);
  EXPECT_EQ(frames[2].source[1], 2);
  frames = alignCameraTimes({ref, other}, kPeriod, 0.005);
  EXPECT_EQ(frames[0].source[1], -1);
  EXPECT_EQ(frames[2].source[1], 2);
}

TEST(BagAlignment, AutomaticOffsetsOnlyForCamerasOnAnotherClock) {
  const std::vector<double> a = {10.0, 10.1}, b = {10.2, 10.3}, c = {5000.5, 5000.6};
  const std::vector<double> offsets = autoClockOffsets({a, b, c});
  EXPECT_EQ(offsets[0], 0.0);
  EXPECT_EQ(offsets[1], 0.0);  // 0.2 s apart: the same clock
  EXPECT_DOUBLE_EQ(offsets[2], 10.0 - 5000.5);
}

/// Depth whose every pixel holds `value`, to tell frames apart after alignment.
cv::Mat marked(const perception::Camera& cam, int value) {
  return cv::Mat(cam.intrinsics.height, cam.intrinsics.width, CV_16UC1, cv::Scalar(value));
}

TEST(BagAlignment, TwoBagsWithOffsetClocksAndADroppedFramePairAsDocumented) {
  const std::string dir = test::scratchDir("clocks");
  const Rig rig = test::smallRig(dir);
  // Camera 0's clock starts at 12.5 s, camera 1's (another device) at 3600.25 s and it exposes
  // 5 ms after camera 0; camera 1 drops its frame 3. Pixel value = 100 * camera + frame.
  {
    RealSenseBagWriter w0(dir + "/cam0.bag", rig.cameras[0], rig.fps, BagCompression::kLz4);
    RealSenseBagWriter w1(dir + "/cam1.bag", rig.cameras[1], rig.fps, BagCompression::kLz4);
    for (int k = 0; k < 6; ++k) {
      w0.addDepth(12.5 + k * kPeriod, static_cast<std::uint32_t>(k), marked(rig.cameras[0], k));
      if (k != 3)
        w1.addDepth(3600.25 + 0.005 + k * kPeriod, static_cast<std::uint32_t>(k),
                    marked(rig.cameras[1], 100 + k));
    }
  }
  monitor::BagSourceOptions options;
  options.zero_time = true;
  const monitor::BagSource source({dir + "/cam0.bag", dir + "/cam1.bag"}, rig, options);
  // Automatic offset: camera 1's first frame onto camera 0's, so the 5 ms phase is lost.
  EXPECT_NEAR(source.clockOffsets()[1], 12.5 - 3600.255, 1e-9);
  ASSERT_EQ(source.size(), 6u);
  monitor::FrameInput in;
  for (std::size_t k = 0; k < 6; ++k) {
    source.read(k, in);
    EXPECT_NEAR(in.t, k * kPeriod, 1e-9);  // zero_time: the timeline starts at 0
    ASSERT_TRUE(in.cameras[0].depth_ok);
    EXPECT_EQ(in.cameras[0].depth.at<std::uint16_t>(0, 0), k);
    if (k == 3) {
      EXPECT_FALSE(in.cameras[1].depth_ok);
      EXPECT_NE(in.cameras[1].depth_fault.find("cam_right: dropout"), std::string::npos);
      EXPECT_NE(in.cameras[1].depth_fault.find("t = 0.1 s"), std::string::npos)
          << in.cameras[1].depth_fault;
      EXPECT_LT(in.cameras[1].t, 0.0);
    } else {
      ASSERT_TRUE(in.cameras[1].depth_ok) << in.cameras[1].depth_fault;
      EXPECT_EQ(in.cameras[1].depth.at<std::uint16_t>(0, 0), 100 + k);
    }
  }
  // With the true offset (the 5 ms phase kept) the pairing is the same.
  options.clock_offsets = {0.0, 12.5 - 3600.25};
  const monitor::BagSource exact({dir + "/cam0.bag", dir + "/cam1.bag"}, rig, options);
  exact.read(4, in);
  EXPECT_EQ(in.cameras[1].depth.at<std::uint16_t>(0, 0), 104);
  EXPECT_NEAR(in.cameras[1].t, 4 * kPeriod + 0.005, 1e-9);
}

}  // namespace
}  // namespace sepmon::io
