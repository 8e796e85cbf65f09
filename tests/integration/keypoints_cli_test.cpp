// End to end: `sepmon keypoints` on short simulated recordings (walk_past, moved so that the
// person is 1.5–3 m from both cameras from the first frame): one record per frame, the schema,
// accuracy and covariance consistency against the simulator's ground truth, for two depth
// cameras and for two 2D-only cameras; Type B after its warm-up; bad input.
#include <gtest/gtest.h>

#include <unistd.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "sepmon/common/types.hpp"
#include "sepmon/io/rig.hpp"
#include "sepmon/sim/scenario.hpp"
#include "sepmon/sim/simulator.hpp"

namespace fs = std::filesystem;
using sepmon::Mat3;
using sepmon::Vec3;

namespace {

constexpr long kFrames = 24;
constexpr double kChi2_3_95 = 7.814727903251178;  // 95 % quantile of χ²(3)

// What the test compares against: per frame and keypoint, the truth and whether it counts
// (seen by every camera, 1.5–3 m from each).
struct Truth {
  std::vector<std::vector<Vec3>> keypoints;
  std::vector<std::vector<bool>> counted;
};

class KeypointsCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(sepmon::test::freshProcessDir("sepmon_keypoints_cli"));
    depth_ = new Truth(simulate(*dir_ + "/rec", true));
    flat_ = new Truth(simulate(*dir_ + "/rec2d", false));
    // The simulator's detector: 1.5 px at confidences around 0.8, so sigma(c) = s/sqrt(c)
    // with s = 1.5·sqrt(0.8) = 1.342 px; short Type B warm-up so that 24 frames reach it.
    std::ofstream(*dir_ + "/sim.yaml")
        << "keypoints: {sigma_px: 1.342, warmup_frames: 8, window_frames: 30}\n";
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete depth_;
    delete flat_;
  }

  // walk_past, started at y = 0.5 m so that the person is in range from frame 0.
  static Truth simulate(const std::string& out, bool with_depth) {
    sepmon::sim::Scenario scenario =
        sepmon::sim::loadScenario(SEPMON_SOURCE_DIR "/data/scenarios/walk_past.yaml");
    scenario.human.motion.start = {1.6, 0.5};
    scenario.human.motion.end = {1.6, -2.2};
    scenario.human.motion.start_time = 0.0;
    for (auto& cam : scenario.cameras) cam.camera.has_depth = with_depth;
    sepmon::sim::Simulator simulator(std::move(scenario));
    Truth truth;
    const auto& cameras = simulator.scenario().cameras;
    simulator.run(out, kFrames, true, [&](long, long) {
      const sepmon::sim::SimFrame& f = simulator.frame();
      truth.keypoints.push_back(f.keypoints);
      std::vector<bool> counted(f.keypoints.size(), true);
      for (std::size_t k = 0; k < f.keypoints.size(); ++k) {
        for (std::size_t c = 0; c < cameras.size(); ++c) {
          const double d = (f.keypoints[k] - cameras[c].camera.T_world_camera.translation()).norm();
          counted[k] = counted[k] && f.visible[c][k] && d >= 1.5 && d <= 3.0;
        }
      }
      truth.counted.push_back(counted);
    });
    return truth;
  }

  static int run(const std::string& args) {
    return sepmon::test::runSepmon("keypoints " + args, *dir_ + "/stdout.txt",
                                   *dir_ + "/stderr.txt");
  }
  // 2D + depth with the simulator's noise model: 1.342 px detections, independent depth noise.
  static int runWithDepthAndTheSimulatorsNoise(const std::string& out) {
    return run(*dir_ + "/rec --source openpose2d --independent-depth-noise --config " + *dir_ +
               "/sim.yaml --out " + out);
  }
  static std::string stderrText() { return sepmon::test::readText(*dir_ + "/stderr.txt"); }
  static std::vector<nlohmann::json> readRecords(const std::string& path) {
    std::vector<nlohmann::json> out;
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line));
    return out;
  }
  static Mat3 matrix(const nlohmann::json& j) {
    Mat3 m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m(r, c) = j.at(r).at(c).get<double>();
    return m;
  }

  struct Accuracy {
    int n = 0, inside = 0;
    double sum = 0.0, nse = 0.0;
    double mpjpe() const { return sum / n; }
    double coverage() const { return static_cast<double>(inside) / n; }
  };
  // MPJPE and the share of errors inside the 95 % ellipsoid of `cov_key`.
  static Accuracy accuracy(const std::vector<nlohmann::json>& records, const Truth& truth,
                           const std::string& cov_key) {
    Accuracy a;
    for (const nlohmann::json& r : records) {
      const auto f = static_cast<std::size_t>(r["frame"].get<long>());
      const auto& kps = r["keypoints"];
      for (std::size_t k = 0; k < kps.size(); ++k) {
        if (!kps[k]["valid"].get<bool>() || !truth.counted[f][k] || !kps[k].contains(cov_key))
          continue;
        const Vec3 p(kps[k]["p"][0].get<double>(), kps[k]["p"][1].get<double>(),
                     kps[k]["p"][2].get<double>());
        const Vec3 err = p - truth.keypoints[f][k];
        const double nse = err.dot(matrix(kps[k][cov_key]).ldlt().solve(err));
        ++a.n;
        a.sum += err.norm();
        a.nse += nse;
        a.inside += nse <= kChi2_3_95 ? 1 : 0;
      }
    }
    return a;
  }
  // The coverage of a consistent 95 % ellipsoid is binomial: SE = sqrt(0.95·0.05/n); accept
  // 4 SE either side (a false alarm once in ~16000 runs), and at least 90–99 % as the issue asks
  // when 4 SE is tighter than that.
  static void expectConsistent(const Accuracy& a, const char* what) {
    const double se = std::sqrt(0.95 * 0.05 / a.n);
    const double band = std::max(4.0 * se, 0.04);
    std::printf(
        "%s: %d keypoints, MPJPE %.1f mm, coverage %.3f (accepted %.3f–%.3f), mean NSE %.2f\n",
        what, a.n, 1e3 * a.mpjpe(), a.coverage(), 0.95 - band, std::min(1.0, 0.95 + band),
        a.nse / a.n);
    EXPECT_LE(a.mpjpe(), 0.03) << what;
    EXPECT_GE(a.coverage(), 0.95 - band) << what;
    EXPECT_LE(a.coverage(), 0.95 + band) << what;
  }

  static std::string* dir_;
  static Truth* depth_;
  static Truth* flat_;
};
std::string* KeypointsCliTest::dir_ = nullptr;
Truth* KeypointsCliTest::depth_ = nullptr;
Truth* KeypointsCliTest::flat_ = nullptr;

TEST_F(KeypointsCliTest, WritesOneRecordPerFrameWithTheSchema) {
  const std::string out = *dir_ + "/schema.jsonl";
  ASSERT_EQ(run(*dir_ + "/rec --out " + out), 0) << stderrText();
  const std::vector<nlohmann::json> records = readRecords(out);
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));
  for (std::size_t i = 0; i < records.size(); ++i) {
    const nlohmann::json& r = records[i];
    EXPECT_EQ(r["schema"], "sepmon.keypoints/1");
    EXPECT_EQ(r["frame"].get<long>(), static_cast<long>(i));
    EXPECT_NEAR(r["t"].get<double>(), static_cast<double>(i) / 30.0, 1e-9);
    EXPECT_EQ(r["model"], "BODY_25");
    // Both sources exist; auto lifts the 2D detections with depth, as the monitor does.
    EXPECT_EQ(r["source"], "openpose2d+depth");
    EXPECT_GE(r["person"]["index"].get<int>(), 0) << "frame " << i;
    EXPECT_FALSE(r["person"]["reason"].get<std::string>().empty());
    EXPECT_TRUE(r["faults"].empty());
    ASSERT_EQ(r["keypoints"].size(), 25u);
    int valid = 0;
    for (const nlohmann::json& k : r["keypoints"]) {
      EXPECT_TRUE(k["name"].is_string());
      if (!k["valid"].get<bool>()) {
        EXPECT_FALSE(k.contains("p"));
        continue;
      }
      ++valid;
      ASSERT_EQ(k["p"].size(), 3u);
      const Mat3 c = matrix(k["cov"]);
      EXPECT_LT((c - c.transpose()).norm(), 1e-12 * c.norm());
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat3>(c).eigenvalues().minCoeff(), 0.0);
      const std::string source = k["source"].get<std::string>();
      EXPECT_TRUE(source == "lifted" || source == "fused" || source == "triangulated") << source;
      // Type B is not reliable before 90 frames (the default warm-up), but the covariance the
      // monitor would propagate is written beside its estimate.
      EXPECT_EQ(k.contains("cov_combined"), k.contains("sigma_b"));
    }
    EXPECT_EQ(r["keypoints_valid"].get<int>(), valid);
    EXPECT_FALSE(r["type_b"]["reliable"].get<bool>());
    EXPECT_GE(r["latency_ms"].get<double>(), 0.0);
  }
}

TEST_F(KeypointsCliTest, TwoDepthCamerasGiveCentimetreKeypointsWithConsistentCovariances) {
  const std::string out = *dir_ + "/depth.jsonl";
  ASSERT_EQ(runWithDepthAndTheSimulatorsNoise(out), 0) << stderrText();
  const std::vector<nlohmann::json> records = readRecords(out);
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));
  int fused = 0;
  for (const nlohmann::json& r : records) {
    EXPECT_EQ(r["source"], "openpose2d+depth");
    for (const nlohmann::json& k : r["keypoints"]) fused += k.value("source", "") == "fused";
  }
  EXPECT_GT(fused, kFrames * 10);  // most keypoints rest on both cameras' 2D and depth
  const Accuracy a = accuracy(records, *depth_, "cov");
  ASSERT_GT(a.n, 200);  // ≈ 24 frames × ~15 counted keypoints
  expectConsistent(a, "2 depth cameras, Type A");
}

TEST_F(KeypointsCliTest, TypeBCovariancesAppearWithTheEstimateAndOnlyAdd) {
  const std::string out = *dir_ + "/typeb.jsonl";
  ASSERT_EQ(runWithDepthAndTheSimulatorsNoise(out), 0) << stderrText();
  const std::vector<nlohmann::json> records = readRecords(out);
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));
  int reliable_frames = 0, combined = 0;
  for (const nlohmann::json& r : records) {
    const bool reliable = r["type_b"]["reliable"].get<bool>();
    reliable_frames += reliable;
    for (const nlohmann::json& k : r["keypoints"]) {
      if (!k["valid"].get<bool>()) continue;
      // The covariance the monitor propagates, as soon as the keypoint has a Type B estimate
      // (reliable or not: the monitor's evidence check decides what that is worth).
      EXPECT_EQ(k.contains("cov_combined"), k.contains("sigma_b"));
      if (!k.contains("cov_combined")) continue;
      ++combined;
      // Σ_combined − Σ_A = σ_B²·I (σ_B is the excess over Type A): never smaller than Type A.
      const Mat3 extra = matrix(k["cov_combined"]) - matrix(k["cov"]);
      const double s2 = k["sigma_b"].get<double>() * k["sigma_b"].get<double>();
      EXPECT_NEAR((extra - s2 * Mat3::Identity()).norm(), 0.0, 1e-12 + 1e-9 * s2);
    }
  }
  // The warm-up is 8 samples per segment: the estimate can be reliable from the 8th frame on
  // (index 7) at the earliest, never before.
  EXPECT_GT(reliable_frames, 0);
  EXPECT_LE(reliable_frames, kFrames - 7);
  EXPECT_GT(combined, 0);
  for (int i = 0; i < 7; ++i) EXPECT_FALSE(records[i]["type_b"]["reliable"].get<bool>());
}

TEST_F(KeypointsCliTest, TwoCamerasWithoutDepthTriangulateFrom2DAlone) {
  const std::string out = *dir_ + "/flat.jsonl";
  ASSERT_EQ(run(*dir_ + "/rec2d --source openpose2d --config " + *dir_ + "/sim.yaml --out " + out),
            0)
      << stderrText();
  const std::vector<nlohmann::json> records = readRecords(out);
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));
  for (const nlohmann::json& r : records) {
    EXPECT_EQ(r["source"], "openpose2d");
    for (const nlohmann::json& k : r["keypoints"]) {
      if (k["valid"].get<bool>()) {
        EXPECT_EQ(k["source"], "triangulated");
      }
    }
  }
  const Accuracy a = accuracy(records, *flat_, "cov");
  ASSERT_GT(a.n, 200);
  expectConsistent(a, "2 cameras without depth, Type A");
}

TEST_F(KeypointsCliTest, OpenPose3DFilesAreTakenWithTheirNoiseModel) {
  const std::string out = *dir_ + "/op3d.jsonl";
  ASSERT_EQ(run(*dir_ + "/rec --source openpose3d --out " + out), 0) << stderrText();
  const std::vector<nlohmann::json> records = readRecords(out);
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));
  // The simulator writes 3D keypoints with 1 cm per axis, the observer's default sigma_3d.
  const Accuracy a = accuracy(records, *depth_, "cov");
  ASSERT_GT(a.n, 200);
  expectConsistent(a, "OpenPose 3D files");
}

TEST_F(KeypointsCliTest, BadInputExitsWithCodeTwoNamingTheFile) {
  EXPECT_EQ(run(*dir_ + "/no_such_recording"), 2);
  EXPECT_NE(stderrText().find("no_such_recording"), std::string::npos) << stderrText();

  // A copy of the recording with one truncated OpenPose file: every frame is still written,
  // that frame says why its keypoints are missing, and the exit code is 2 naming the file.
  const std::string bad = *dir_ + "/bad";
  fs::remove_all(bad);
  fs::copy(*dir_ + "/rec", bad, fs::copy_options::recursive);
  const std::string broken = bad + "/cameras/cam_left/openpose/000005_keypoints.json";
  ASSERT_TRUE(fs::exists(broken));
  std::string text;
  {
    std::ifstream in(broken);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::ofstream(broken, std::ios::trunc) << text.substr(0, text.size() / 2);
  const std::string out = *dir_ + "/bad.jsonl";
  EXPECT_EQ(run(bad + " --source openpose2d --out " + out), 2);
  EXPECT_NE(stderrText().find(broken), std::string::npos) << stderrText();
  const std::vector<nlohmann::json> records = readRecords(out);
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));
  for (const nlohmann::json& r : records) {
    bool names_file = false;
    for (const auto& f : r["faults"])
      names_file |= f.get<std::string>().find(broken) != std::string::npos;
    EXPECT_EQ(names_file, r["frame"].get<long>() == 5) << "frame " << r["frame"];
  }

  // Without OpenPose output the depth images are the source: the monitor's skeleton fitter,
  // which has nothing to fit while the background is learned (the first 30 frames; the
  // recording has 24).
  fs::remove_all(bad + "/keypoints3d");
  for (const auto& cam : fs::directory_iterator(bad + "/cameras"))
    fs::remove_all(cam.path() / "openpose");
  const std::string fitted = *dir_ + "/fitted.jsonl";
  EXPECT_EQ(run(bad + " --out " + fitted), 0) << stderrText();
  const std::vector<nlohmann::json> fits = readRecords(fitted);
  ASSERT_EQ(fits.size(), static_cast<std::size_t>(kFrames));
  for (const nlohmann::json& r : fits) {
    EXPECT_EQ(r["source"], "fitted");
    EXPECT_EQ(r["keypoints_valid"].get<int>(), 0) << "frame " << r["frame"];
    bool learning = false;
    for (const auto& f : r["faults"])
      learning |= f.get<std::string>().find("background model learning") != std::string::npos;
    EXPECT_TRUE(learning) << "frame " << r["frame"];
  }
  // No keypoint source at all: no OpenPose output and no depth cameras.
  sepmon::io::Rig rig = sepmon::io::readRig(bad + "/rig.yaml");
  for (auto& cam : rig.cameras) cam.has_depth = false;
  sepmon::io::writeRig(rig, bad + "/rig.yaml");
  EXPECT_EQ(run(bad), 2);
  EXPECT_NE(stderrText().find("no keypoint source"), std::string::npos) << stderrText();
}

}  // namespace
