// RealSense-layout bags: a recording written as one bag per camera (the SDK's topics, types
// and headers) reads back frame for frame identical, with every chunk compression; a bag
// without depth topics is an error naming file and topics; intrinsics that differ from the rig
// are a warning naming both values; plain ROS topics and a JointState topic are read too.
//
// GCC 12 at -O3 reports a false -Wnonnull inside std::vector<double>::_M_assign_aux for this
// file (memmove of zero bytes from an empty vector's null data pointer, which is never
// executed); no line of the test is named. Silenced here only.
#pragma GCC diagnostic ignored "-Wnonnull"
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "bag_test_support.hpp"
#include "sepmon/common/error.hpp"
#include "sepmon/io/realsense_bag.hpp"
#include "sepmon/io/ros_messages.hpp"
#include "sepmon/monitor/bag_source.hpp"

namespace sepmon::io {
namespace {

bool sameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

class RealSenseBagTest : public ::testing::TestWithParam<BagCompression> {};

TEST_P(RealSenseBagTest, RecordingWrittenAsBagsReadsBackFrameForFrame) {
  const std::string dir = test::scratchDir("roundtrip");
  constexpr int kFrames = 9;
  test::writeSyntheticRecording(dir, kFrames, /*missing=*/4);
  const Recording rec = Recording::open(dir + "/rec");
  for (int c = 0; c < 2; ++c)
    writeRealSenseBag(rec, c, dir + "/cam" + std::to_string(c) + ".bag", GetParam());
  monitor::BagSourceOptions options;
  options.joints_csv = dir + "/rec/robot/joint_states.csv";
  const monitor::BagSource source({dir + "/cam0.bag", dir + "/cam1.bag"}, rec.rig(), options);
  EXPECT_TRUE(source.warnings().empty()) << source.warnings().front();
  EXPECT_EQ(source.clockOffsets(), (std::vector<double>{0.0, 0.0}));  // one clock: 3 ms apart
  ASSERT_EQ(source.size(), rec.numFrames());
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(source.rig().cameras[c].intrinsics.fx, rec.rig().cameras[c].intrinsics.fx);
    EXPECT_EQ(source.rig().cameras[c].depth_scale, rec.rig().cameras[c].depth_scale);
  }
  monitor::FrameInput in;
  cv::Mat expected;
  for (std::size_t i = 0; i < rec.numFrames(); ++i) {
    source.read(i, in);
    const FrameRecord& row = rec.frames()[i];
    EXPECT_EQ(in.frame, row.frame);
    // ROS time has 1 ns resolution: times come back to within half of it.
    EXPECT_NEAR(in.t, row.t, 0.5e-9);
    for (int c = 0; c < 2; ++c) {
      const monitor::CameraInput& cam = in.cameras[static_cast<std::size_t>(c)];
      if (c == 1 && i == 4) {
        EXPECT_FALSE(cam.depth_ok);
        EXPECT_NE(cam.depth_fault.find("cam_right: dropout"), std::string::npos) << cam.depth_fault;
        continue;
      }
      ASSERT_TRUE(cam.depth_ok) << cam.depth_fault;
      EXPECT_NEAR(cam.t, row.t_camera[static_cast<std::size_t>(c)], 0.5e-9);
      rec.depth(i, c, expected);
      EXPECT_TRUE(sameImage(cam.depth, expected)) << "frame " << i << " camera " << c;
    }
    ASSERT_TRUE(in.q_ok) << in.q_fault;
    // q is read at t, which is within 0.5 ns; the synthetic joints move at most
    // 0.05 * 41 rad per 1/60 s = 123 rad/s, so q agrees to 123 * 0.5e-9 = 6.2e-8 rad.
    EXPECT_LT((in.q - rec.jointState(i)).cwiseAbs().maxCoeff(), 6.2e-8);
  }
}

INSTANTIATE_TEST_SUITE_P(Compressions, RealSenseBagTest,
                         ::testing::Values(BagCompression::kNone, BagCompression::kBz2,
                                           BagCompression::kLz4));

TEST(RealSenseBagLayout, HasTheSdkTopicsTypesAndFileVersion) {
  const std::string dir = test::scratchDir("layout");
  test::writeSyntheticRecording(dir, 2);
  const Recording rec = Recording::open(dir + "/rec");
  writeRealSenseBag(rec, 0, dir + "/cam0.bag", BagCompression::kLz4);
  BagReader bag(dir + "/cam0.bag");
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"/file_version", "std_msgs/UInt32"},
      {"/device_0/info", "diagnostic_msgs/KeyValue"},
      {"/device_0/sensor_0/info", "diagnostic_msgs/KeyValue"},
      {"/device_0/sensor_0/option/Depth_Units/value", "std_msgs/Float32"},
      {"/device_0/sensor_0/option/Depth_Units/description", "std_msgs/String"},
      {"/device_0/sensor_0/Depth_0/info", "realsense_msgs/StreamInfo"},
      {"/device_0/sensor_0/Depth_0/info/camera_info", "sensor_msgs/CameraInfo"},
      {"/device_0/sensor_0/Depth_0/tf/0", "geometry_msgs/Transform"},
      {"/device_0/sensor_0/Depth_0/image/data", "sensor_msgs/Image"},
      {"/device_0/sensor_0/Depth_0/image/metadata", "diagnostic_msgs/KeyValue"}};
  for (const auto& [topic, type] : expected) EXPECT_EQ(bag.topicType(topic), type) << topic;
  const BagMessageView v = bag.read(bag.messages("/file_version").front());
  EXPECT_EQ(ros::decodeUInt32(v.data, v.size, "file_version"), 3u);
  DepthBag depth(dir + "/cam0.bag");
  EXPECT_TRUE(depth.sdkLayout());
  EXPECT_EQ(depth.fps(), 30.0);
  EXPECT_EQ(depth.depthScaleSource(), "/device_0/sensor_0/option/Depth_Units/value");
  EXPECT_FLOAT_EQ(static_cast<float>(depth.depthScale()), 0.001f);
  // The SDK's image: mono16, little-endian, step = 2 * width, seq = frame number.
  const BagMessageView img = bag.read(bag.messages(realsense::depthImageTopic()).back());
  ros::ImageInfo info;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  ros::decodeImage(img.data, img.size, "image", info, data, size);
  EXPECT_EQ(info.encoding, "mono16");
  EXPECT_EQ(info.step, 128u);
  EXPECT_EQ(info.header.seq, 1u);
  EXPECT_FLOAT_EQ(info.depth_units, 0.001f);
}

TEST(RealSenseBagErrors, BagWithoutDepthTopicNamesFileAndTopics) {
  const std::string dir = test::scratchDir("nodepth");
  {
    BagWriter w(dir + "/joints.bag");
    const auto c = w.addConnection("/joint_states", ros::kJointState.name, ros::kJointState.md5sum,
                                   ros::kJointState.definition);
    ros::JointState s;
    s.name = {"a"};
    s.position = {0.5};
    std::vector<std::uint8_t> buf;
    ros::encodeJointState(s, buf);
    w.write(c, 5, buf);
  }
  try {
    DepthBag bag(dir + "/joints.bag");
    FAIL() << "a bag without depth opened";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(dir + "/joints.bag"), std::string::npos) << what;
    EXPECT_NE(what.find("no depth image topic"), std::string::npos) << what;
    EXPECT_NE(what.find("/joint_states"), std::string::npos) << what;  // the topics it has
  }
  DepthBagOptions wrong;
  wrong.depth_topic = "/joint_states";
  try {
    DepthBag bag(dir + "/joints.bag", wrong);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor_msgs/JointState, not sensor_msgs/Image"),
              std::string::npos)
        << e.what();
  }
}

TEST(RealSenseBagErrors, MismatchedIntrinsicsAreAWarningNamingBothValues) {
  const std::string dir = test::scratchDir("mismatch");
  test::writeSyntheticRecording(dir, 3);
  const Recording rec = Recording::open(dir + "/rec");
  for (int c = 0; c < 2; ++c) writeRealSenseBag(rec, c, dir + "/cam" + std::to_string(c) + ".bag");
  Rig rig = rec.rig();
  rig.cameras[1].intrinsics.fx = 41.5;  // the bag says 40.5
  rig.cameras[0].depth_scale = 0.0005;  // the bag says 0.001
  const monitor::BagSource source({dir + "/cam0.bag", dir + "/cam1.bag"}, rig, {});
  ASSERT_EQ(source.warnings().size(), 2u);
  const std::string depth = source.warnings()[0], fx = source.warnings()[1];
  EXPECT_NE(depth.find("cam_left"), std::string::npos) << depth;
  EXPECT_NE(depth.find("depth_scale differs: rig 0.0005, bag 0.00100000005"), std::string::npos)
      << depth;
  EXPECT_NE(fx.find("cam_right"), std::string::npos) << fx;
  EXPECT_NE(fx.find("fx differs: rig 41.5, bag 40.5"), std::string::npos) << fx;
  EXPECT_NE(fx.find("/device_0/sensor_0/Depth_0/info/camera_info"), std::string::npos) << fx;
  // The bag's values are the ones used.
  EXPECT_EQ(source.rig().cameras[1].intrinsics.fx, 40.5);
  EXPECT_FLOAT_EQ(static_cast<float>(source.rig().cameras[0].depth_scale), 0.001f);
  // A different image size cannot be reconciled: an error naming the sizes.
  rig.cameras[1].intrinsics.width = 80;
  try {
    monitor::BagSource bad({dir + "/cam0.bag", dir + "/cam1.bag"}, rig, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("64x48 but rig camera 'cam_right' is 80x48"),
              std::string::npos)
        << e.what();
  }
}

TEST(RealSenseBagTopics, PlainRosTopicsChosenByNameAndAJointStateTopic) {
  const std::string dir = test::scratchDir("plain");
  const Rig rig = test::smallRig(dir);
  const perception::Camera& cam = rig.cameras[0];
  std::mt19937 rng(11);
  std::vector<cv::Mat> depth;
  {
    BagWriter w(dir + "/ros.bag", BagCompression::kBz2);
    const auto img = w.addConnection("/camera/depth/image_rect_raw", ros::kImage.name,
                                     ros::kImage.md5sum, ros::kImage.definition);
    const auto inf = w.addConnection("/camera/depth/camera_info", ros::kCameraInfo.name,
                                     ros::kCameraInfo.md5sum, ros::kCameraInfo.definition);
    const auto js = w.addConnection("/robot/joints", ros::kJointState.name, ros::kJointState.md5sum,
                                    ros::kJointState.definition);
    std::vector<std::uint8_t> buf;
    ros::CameraInfo info;
    info.width = 64;
    info.height = 48;
    info.distortion_model = "plumb_bob";
    info.D = {0, 0, 0, 0, 0};
    info.K = {40.5, 0, 31.5, 0, 40.25, 23.75, 0, 0, 1};
    ros::encodeCameraInfo(info, buf);
    w.write(inf, 1000000000ull, buf);
    for (int k = 0; k < 4; ++k) {
      depth.push_back(test::randomDepth(cam, rng));
      ros::ImageInfo im;
      im.header.stamp = ros::Time::fromSeconds(1.0 + k / 30.0);
      im.width = 64;
      im.height = 48;
      im.encoding = "16UC1";
      im.step = 128;
      ros::encodeImage(im, depth.back().data, 64 * 48 * 2, buf);
      w.write(img, im.header.stamp.nanoseconds(), buf);
    }
    for (int k = 0; k < 10; ++k) {
      ros::JointState s;
      s.header.stamp = ros::Time::fromSeconds(0.95 + k / 60.0);
      s.name = {"j1", "j2"};
      s.position = {0.01 * k, -0.02 * k};
      ros::encodeJointState(s, buf);
      w.write(js, s.header.stamp.nanoseconds(), buf);
    }
  }
  Rig one = rig;
  one.cameras.resize(1);
  monitor::BagSourceOptions options;
  options.depth.depth_topic = "/camera/depth/image_rect_raw";
  options.joints_topic = "/robot/joints";
  const monitor::BagSource source({dir + "/ros.bag"}, one, options);
  EXPECT_TRUE(source.warnings().empty());
  ASSERT_EQ(source.size(), 4u);
  monitor::FrameInput in;
  for (std::size_t i = 0; i < 4; ++i) {
    source.read(i, in);
    ASSERT_TRUE(in.cameras[0].depth_ok) << in.cameras[0].depth_fault;
    EXPECT_TRUE(sameImage(in.cameras[0].depth, depth[i]));
    ASSERT_TRUE(in.q_ok) << in.q_fault;
    // Joint samples every 1/60 s from 0.95 s, linear in time: q1 = 0.01 * 60 * (t - 0.95).
    EXPECT_NEAR(in.q[0], 0.6 * (in.t - 0.95), 1e-9);
    EXPECT_NEAR(in.q[1], -1.2 * (in.t - 0.95), 1e-9);
  }
}

}  // namespace
}  // namespace sepmon::io
