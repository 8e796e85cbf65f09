// Configuration is validated before the first frame (issue 9): in the rig, the monitor
// configuration and the scenario, an unknown key or an impossible value (negative noise, λ < 0,
// a frame rate <= 0, a negative sigma) is an InputError naming the file and the key; a camera
// that cannot watch the robot (looking away, the base outside its image or depth range, placed
// inside the robot's base) is an InputError naming the camera's pose key.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>

#include "sepmon/common/error.hpp"
#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/io/rig.hpp"
#include "sepmon/monitor/camera_placement.hpp"
#include "sepmon/monitor/monitor_config.hpp"
#include "sepmon/sim/scenario.hpp"

namespace sepmon::monitor {
namespace {

const std::string kDataDir = SEPMON_SOURCE_DIR "/data";

// A rig of the bundled cell: two cameras in opposite corners looking at the UR10e's base.
const char* kRig = R"(
fps: 30
cameras:
  - name: cam_left
    fx: 424
    fy: 424
    cx: 424
    cy: 240
    T_world_camera: {translation: [2.4, 1.9, 2.2], quaternion: [1, 0, 0, 0]}
    noise: {subpixel: 0.08, baseline: 0.05, sigma_px: 0.3, min_range: 0.2, max_range: 6.0}
  - name: cam_right
    fx: 424
    fy: 424
    cx: 424
    cy: 240
    T_world_camera: {translation: [-1.3, -1.7, 2.3], quaternion: [1, 0, 0, 0]}
robot:
  urdf: robots/ur10e/ur10e.urdf
  T_world_base: {translation: [0, 0, 0.75], quaternion: [1, 0, 0, 0]}
  joint_sigma: 1.0e-4
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "test setup: '" << from << "' not in the text";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Expects `parse` to throw an InputError of `file` whose key is exactly `key`.
void expectKeyError(const std::function<void()>& parse, const std::string& file,
                    const std::string& key) {
  try {
    parse();
    ADD_FAILURE() << "no error for '" << key << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_EQ(e.field(), key) << e.what();
  }
}

void expectRigError(const std::string& yaml, const std::string& key) {
  expectKeyError([&] { io::parseRig(yaml, kDataDir, "cell_rig.yaml"); }, "cell_rig.yaml", key);
}
void expectMonitorError(const std::string& yaml, const std::string& key) {
  expectKeyError([&] { parseMonitorConfig(yaml, "cell_monitor.yaml"); }, "cell_monitor.yaml", key);
}
void expectScenarioError(const std::string& yaml, const std::string& key) {
  expectKeyError([&] { sim::parseScenario(yaml, kDataDir + "/scenarios", "cell_scenario.yaml"); },
                 "cell_scenario.yaml", key);
}

TEST(ConfigValidationTest, TheUnmodifiedFilesAreAccepted) {
  EXPECT_NO_THROW(io::parseRig(kRig, kDataDir, "cell_rig.yaml"));
  EXPECT_NO_THROW(parseMonitorConfig(slurp(kDataDir + "/configs/simulated_rig.yaml"), "c.yaml"));
  EXPECT_NO_THROW(sim::parseScenario(slurp(kDataDir + "/scenarios/approach_and_reach.yaml"),
                                     kDataDir + "/scenarios", "s.yaml"));
}

TEST(ConfigValidationTest, UnknownKeysAreErrorsInEveryFile) {
  expectRigError(replaced(kRig, "fps: 30", "fps: 30\nframe_rate: 30"), "frame_rate");
  expectRigError(replaced(kRig, "sigma_px: 0.3", "sigma_pix: 0.3"), "cameras[0].noise.sigma_pix");
  expectRigError(replaced(kRig, "  joint_sigma: 1.0e-4", "  joint_sigma: 1.0e-4\n  speed: 1"),
                 "robot.speed");
  expectMonitorError("safety: {lamda: 0.5}\n", "safety.lamda");
  expectMonitorError("evidence: {max_skew: 0.1}\n", "evidence.max_skew");
  expectMonitorError("pmu: {trials: 1000}\ntrials: 1000\n", "trials");
  const std::string scenario = slurp(kDataDir + "/scenarios/approach_and_reach.yaml");
  expectScenarioError(replaced(scenario, "fps: 30", "fps: 30\nframerate: 30"), "framerate");
  expectScenarioError(replaced(scenario, "  sigma_px: 1.5", "  sigma_pixel: 1.5"),
                      "detections.sigma_pixel");
}

TEST(ConfigValidationTest, ImpossibleValuesAreErrorsNamingTheKey) {
  // Frame rate zero or negative.
  expectRigError(replaced(kRig, "fps: 30", "fps: 0"), "fps");
  expectRigError(replaced(kRig, "fps: 30", "fps: -30"), "fps");
  const std::string scenario = slurp(kDataDir + "/scenarios/approach_and_reach.yaml");
  expectScenarioError(replaced(scenario, "fps: 30", "fps: -30"), "fps");
  // Negative noise and sigmas.
  expectRigError(replaced(kRig, "subpixel: 0.08", "subpixel: -0.08"), "cameras[0].noise.subpixel");
  expectRigError(replaced(kRig, "sigma_px: 0.3", "sigma_px: -0.3"), "cameras[0].noise.sigma_px");
  expectRigError(replaced(kRig, "baseline: 0.05", "baseline: 0"), "cameras[0].noise.baseline");
  expectRigError(replaced(kRig, "joint_sigma: 1.0e-4", "joint_sigma: -1.0e-4"),
                 "robot.joint_sigma");
  expectMonitorError("keypoints: {sigma_px: -1.5}\n", "keypoints.sigma_px");
  expectScenarioError(replaced(scenario, "  sigma_px: 1.5", "  sigma_px: -1.5"),
                      "detections.sigma_px");
  // λ < 0 and the other terms of the protective separation distance.
  expectMonitorError("safety: {lambda: -0.1}\n", "safety.lambda");
  expectMonitorError("safety: {v_human: -1.6}\n", "safety.v_human");
  expectMonitorError("safety: {reaction_time: -0.1}\n", "safety.reaction_time");
  expectMonitorError("safety: {warning_margin: -0.2}\n", "safety.warning_margin");
  // Evidence and PMU settings that would make every frame meaningless.
  expectMonitorError("evidence: {max_camera_skew: -0.01}\n", "evidence.max_camera_skew");
  expectMonitorError("evidence: {min_valid_keypoints: 0}\n", "evidence.min_valid_keypoints");
  expectMonitorError("pmu: {trials: 0}\n", "pmu.trials");
  expectMonitorError("pmu: {coverage: 1.5}\n", "pmu.coverage");
  // Not a number at all.
  expectMonitorError("safety: {lambda: .nan}\n", "safety.lambda");
}

// A camera pose looking from `eye` at `target` (camera frame: z ahead, x right, y down).
std::string lookAtPose(const Vec3& eye, const Vec3& target) {
  const Vec3 z = (target - eye).normalized();
  const Vec3 x = z.cross(Vec3::UnitZ()).normalized();
  const Vec3 y = z.cross(x);
  Mat3 R;
  R << x, y, z;
  std::ostringstream os;
  os.precision(17);
  os << "{matrix: [";
  for (int r = 0; r < 3; ++r)
    os << "[" << R(r, 0) << ", " << R(r, 1) << ", " << R(r, 2) << ", " << eye[r] << "], ";
  os << "[0, 0, 0, 1]]}";
  return os.str();
}

class CameraPlacementTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = std::make_unique<geometry::RobotModel>(
        geometry::RobotModel::fromUrdfFile(kDataDir + "/robots/ur10e/ur10e.urdf"));
  }
  // The rig with camera 1 (cam_right) at `pose`; camera 0 always looks at the base.
  io::Rig rig(const std::string& right_pose, const std::string& extra = "") const {
    std::string text = replaced(kRig, "{translation: [2.4, 1.9, 2.2], quaternion: [1, 0, 0, 0]}",
                                lookAtPose({2.4, 1.9, 2.2}, kBase));
    text = replaced(text, "{translation: [-1.3, -1.7, 2.3], quaternion: [1, 0, 0, 0]}",
                    right_pose + extra);
    io::Rig r = io::parseRig(text, kDataDir, "cell_rig.yaml");
    model_->setBasePose(r.robot.T_world_base);
    return r;
  }
  void expectPlacementError(const io::Rig& r, const std::string& message_part) const {
    try {
      checkCameraPlacement(r, *model_, "cell_rig.yaml");
      ADD_FAILURE() << "no error; expected '" << message_part << "'";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "cell_rig.yaml");
      EXPECT_EQ(e.field(), "cameras[1].T_world_camera") << e.what();
      EXPECT_NE(std::string(e.what()).find("cam_right"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(message_part), std::string::npos) << e.what();
    }
  }
  const Vec3 kBase{0.0, 0.0, 0.75};
  const Vec3 kRightEye{-1.3, -1.7, 2.3};
  std::unique_ptr<geometry::RobotModel> model_;
};

TEST_F(CameraPlacementTest, CamerasThatSeeTheBaseArePlacedWell) {
  EXPECT_NO_THROW(checkCameraPlacement(rig(lookAtPose(kRightEye, kBase)), *model_, "r.yaml"));
  // Looking at the bundled scenarios' target 0.15 m above and 0.9 m beside the base is fine too:
  // the base projects well inside the 90° field of view (fx = cx).
  EXPECT_NO_THROW(
      checkCameraPlacement(rig(lookAtPose(kRightEye, {0.9, 0.3, 0.9})), *model_, "r.yaml"));
}

TEST_F(CameraPlacementTest, ACameraLookingAwayFromTheRobotIsAnError) {
  const Vec3 away = kRightEye + (kRightEye - kBase);  // the base straight behind it
  expectPlacementError(rig(lookAtPose(kRightEye, away)), "behind");
}

TEST_F(CameraPlacementTest, ACameraWhoseImageMissesTheBaseIsAnError) {
  // Turned 70° about the vertical away from the base: the base stays in front (z ≈ 1.5 m) but
  // projects to u ≈ 992 px, beyond the 848 px image and its 5 % margin (890 px).
  const Vec3 d = kBase - kRightEye;
  const double a = 70.0 * M_PI / 180.0;
  const Vec3 turned(std::cos(a) * d.x() - std::sin(a) * d.y(),
                    std::sin(a) * d.x() + std::cos(a) * d.y(), d.z());
  expectPlacementError(rig(lookAtPose(kRightEye, kRightEye + turned)), "does not see");
}

TEST_F(CameraPlacementTest, ABaseBeyondTheDepthRangeIsAnErrorForDepthCamerasOnly) {
  // The base is |(1.3, 1.7, 1.55)| ≈ 2.64 m away, ≈ 2.6 m along the optical axis.
  const std::string pose = lookAtPose(kRightEye, kBase);
  expectPlacementError(rig(pose, "\n    noise: {min_range: 0.2, max_range: 2.0}"), "depth range");
  EXPECT_NO_THROW(checkCameraPlacement(
      rig(pose, "\n    noise: {min_range: 0.2, max_range: 2.0}\n    has_depth: false"), *model_,
      "r.yaml"));
}

TEST_F(CameraPlacementTest, ACameraInsideTheRobotBaseIsAnError) {
  // 5 cm above the mounting flange, inside the base housing (base_link_inertia's cylinder),
  // looking down at the floor: the base origin is ahead of it, so only the inside check fires.
  expectPlacementError(rig(lookAtPose(kBase + Vec3(0.01, 0.0, 0.05), {0.2, 0.0, 0.0})),
                       "inside the robot's link");
}

}  // namespace
}  // namespace sepmon::monitor
