// The monitor on prepared clouds (FrameInput::cloud, as PcdSource gives them): no depth images
// expected, a camera missing from the cloud or an unreadable cloud makes the frame UNKNOWN,
// and without OpenPose input the keypoints come from the skeleton fitter on the cloud.
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <string>

#include "../perception/surface_points_support.hpp"
#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/monitor/fitted_observer.hpp"
#include "sepmon/monitor/monitor.hpp"
#include "sepmon/monitor/pmu_engine.hpp"

namespace sepmon::monitor {
namespace {

using perception::CameraFrameStatus;
using perception::FusedCloud;

bool hasFault(const FrameRecord& r, const std::string& text) {
  for (const std::string& f : r.faults)
    if (f.find(text) != std::string::npos) return true;
  return false;
}

class FittedMonitorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    rig_.cameras = perception::testing::twoCameraRig();
    rig_.cameras[1] =
        perception::testing::lookAtCamera("cam1", Vec3(-1.6, 2.3, 1.7), Vec3(0.0, 0.2, 1.0));
    rig_.robot.urdf = SEPMON_SOURCE_DIR "/data/robots/ur10e/ur10e.urdf";
    rig_.robot.T_world_base = Isometry3::Identity();
    rig_.robot.T_world_base.translate(Vec3(4.0, 4.0, 0.0));  // out of the person's way
    model_ =
        std::make_unique<geometry::RobotModel>(geometry::RobotModel::fromUrdfFile(rig_.robot.urdf));
    model_->setBasePose(rig_.robot.T_world_base);
    config_ = defaultMonitorConfig();
    config_.background.learning_frames = 1;
    config_.pmu.trials = 1000;
  }
  // Frame f with the prepared cloud `points` (world frame) and camera status `status`.
  FrameInput frame(long f, const std::vector<Vec3>& points,
                   std::vector<CameraFrameStatus> status = {CameraFrameStatus::kOk,
                                                            CameraFrameStatus::kOk}) const {
    FrameInput in;
    in.frame = f;
    in.t = f / 30.0;
    in.cameras.resize(2);
    in.q = VecX::Zero(model_->nq());
    in.q_ok = true;
    auto cloud = std::make_shared<FusedCloud>();
    for (const Vec3& p : points) cloud->cloud.push_back(p.cast<float>(), 0);
    cloud->status = std::move(status);
    in.cloud = cloud;
    return in;
  }
  io::Rig rig_;
  std::unique_ptr<geometry::RobotModel> model_;
  MonitorConfig config_;
};

TEST_F(FittedMonitorTest, UsesTheFitterOnlyWithoutAnyOpenPoseInput) {
  FrameInput in;
  in.cameras.resize(2);
  EXPECT_TRUE(usesSkeletonFitter(KeypointSourceKind::kAuto, in));
  EXPECT_TRUE(usesSkeletonFitter(KeypointSourceKind::kFitted, in));
  EXPECT_FALSE(usesSkeletonFitter(KeypointSourceKind::kOpenPose2d, in));
  in.cameras[1].openpose_fault = "cam1: truncated JSON";  // an unreadable file is OpenPose input
  EXPECT_FALSE(usesSkeletonFitter(KeypointSourceKind::kAuto, in));
  EXPECT_TRUE(usesSkeletonFitter(KeypointSourceKind::kFitted, in));
  in.cameras[1].openpose_fault.clear();
  in.keypoints3d = perception::OpenPoseFrame{};
  EXPECT_FALSE(usesSkeletonFitter(KeypointSourceKind::kAuto, in));
}

TEST_F(FittedMonitorTest, APreparedCloudReplacesDepthAndItsGapsAreUnknown) {
  Monitor monitor(rig_, *model_, config_);
  const std::vector<Vec3> wall{Vec3(-2.0, 0.0, 1.0), Vec3(-2.0, 0.1, 1.0), Vec3(-2.0, 0.2, 1.0)};
  FrameRecord r;
  monitor.process(frame(0, wall), r);
  EXPECT_FALSE(hasFault(r, "no depth"));  // the cloud stands in for the depth images
  EXPECT_TRUE(hasFault(r, "background model learning"));
  EXPECT_EQ(r.verdict, Verdict::kUnknown);
  EXPECT_EQ(r.keypoints_valid, 0);  // no keypoints while the background is learned
  monitor.process(frame(1, wall, {CameraFrameStatus::kOk, CameraFrameStatus::kMissing}), r);
  EXPECT_TRUE(hasFault(r, "cam1: missing from the frame's cloud"));
  EXPECT_EQ(r.verdict, Verdict::kUnknown);
  FrameInput bad = frame(2, wall);
  bad.cloud.reset();
  bad.cloud_fault = "cloud: 000002.pcd: truncated";
  monitor.process(bad, r);
  EXPECT_TRUE(hasFault(r, "000002.pcd: truncated"));
  EXPECT_FALSE(hasFault(r, "no depth"));
  EXPECT_EQ(r.verdict, Verdict::kUnknown);
}

TEST_F(FittedMonitorTest, FitsThePersonsKeypointsFromTheCloudAlone) {
  Monitor monitor(rig_, *model_, config_);
  const std::vector<Vec3> wall{Vec3(-2.0, 0.0, 1.0), Vec3(-2.0, 0.1, 1.0), Vec3(-2.0, 0.2, 1.0)};
  FrameRecord r;
  monitor.process(frame(0, wall), r);  // the (empty) background
  std::mt19937 rng(3);
  const std::vector<Vec3> truth = perception::testing::walkingBody25(0.0);
  const std::vector<Vec3> person =
      perception::testing::visibleSurfacePoints(rig_.cameras, truth, 3, rng);
  monitor.process(frame(1, person), r);
  EXPECT_EQ(r.keypoints_valid, 21) << r.person_reason;  // every keypoint on a bone
  EXPECT_EQ(r.person_reason.rfind("fitted to cluster", 0), 0u) << r.person_reason;
  EXPECT_NE(r.person_reason.find("initialised from the cloud"), std::string::npos);
  const PmuInput& kp = monitor.keypoints();
  double err = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (!kp.valid[k]) continue;
    err += (kp.p[k] - truth[k]).norm();
    ++n;
    EXPECT_GT(kp.cov[k].determinant(), 0.0);
  }
  // SkeletonInitTest's worst init is 57 mm on such points; one frame's fit does not undo it.
  EXPECT_LT(err / n, 0.08);
  // The next frame tracks.
  monitor.process(frame(2, person), r);
  EXPECT_NE(r.person_reason.find("tracking"), std::string::npos) << r.person_reason;
}

}  // namespace
}  // namespace sepmon::monitor
