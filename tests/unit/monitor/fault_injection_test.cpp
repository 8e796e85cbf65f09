// Fault injection on a prepared cloud (PCD input): a dropout marks the camera missing from the
// frame's cloud, a corrupt file removes the cloud; the source's cloud is never modified.
#include "sepmon/monitor/fault_injection.hpp"

#include <gtest/gtest.h>

#include <memory>

namespace sepmon::monitor {
namespace {

io::Rig twoCameraRig() {
  io::Rig rig;
  for (const char* name : {"cam_left", "cam_right"}) {
    perception::Camera c;
    c.name = name;
    rig.cameras.push_back(c);
  }
  return rig;
}

FrameInput cloudFrame(const std::shared_ptr<const perception::FusedCloud>& cloud) {
  FrameInput in;
  in.frame = 3;
  in.cameras.resize(2);
  in.cloud = cloud;
  return in;
}

std::shared_ptr<perception::FusedCloud> completeCloud() {
  auto cloud = std::make_shared<perception::FusedCloud>();
  cloud->status = {perception::CameraFrameStatus::kOk, perception::CameraFrameStatus::kOk};
  return cloud;
}

TEST(FaultInjectionTest, ADropoutOnACloudMarksThatCameraMissingAndLeavesTheSourceAlone) {
  const io::Rig rig = twoCameraRig();
  const auto source = completeCloud();
  ASSERT_TRUE(source->complete());
  FaultInjector injector("dropout:cam_right:1", rig, 1);
  FrameInput in = cloudFrame(source);
  injector.apply(in);
  ASSERT_TRUE(in.cloud);
  EXPECT_NE(in.cloud.get(), source.get());
  EXPECT_EQ(in.cloud->status[0], perception::CameraFrameStatus::kOk);
  EXPECT_EQ(in.cloud->status[1], perception::CameraFrameStatus::kMissing);
  EXPECT_FALSE(in.cloud->complete());  // the monitor's evidence check sees it
  EXPECT_TRUE(source->complete());
  ASSERT_EQ(injector.lastInjected().size(), 1u);
  EXPECT_EQ(injector.lastInjected()[0], "injected dropout of cam_right");
}

TEST(FaultInjectionTest, ACorruptCloudIsRemovedWithAFault) {
  const io::Rig rig = twoCameraRig();
  const auto source = completeCloud();
  FaultInjector injector("corrupt:1", rig, 1);
  FrameInput in = cloudFrame(source);
  injector.apply(in);
  EXPECT_FALSE(in.cloud);
  EXPECT_NE(in.cloud_fault.find("injected corrupt"), std::string::npos) << in.cloud_fault;
  EXPECT_EQ(injector.injectedFrames(), 1);
  EXPECT_TRUE(source->complete());
}

TEST(FaultInjectionTest, ProbabilityZeroInjectsNothing) {
  const io::Rig rig = twoCameraRig();
  const auto source = completeCloud();
  FaultInjector injector("dropout:0,corrupt:0", rig, 1);
  FrameInput in = cloudFrame(source);
  injector.apply(in);
  EXPECT_EQ(in.cloud.get(), source.get());
  EXPECT_TRUE(in.cloud_fault.empty());
  EXPECT_TRUE(injector.lastInjected().empty());
}

}  // namespace
}  // namespace sepmon::monitor
