// 3D keypoints of a simulated person from two depth cameras (the simulator's walk_past
// recording: ray-cast D435-like depth, OpenPose-like 2D detections with misses, occlusion and
// false people) against its ground truth: accuracy and covariance consistency.
#include "sepmon/perception/person_triangulation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "sepmon/io/openpose_writer.hpp"
#include "sepmon/perception/openpose_reader.hpp"
#include "sepmon/sim/scenario.hpp"
#include "sepmon/sim/simulator.hpp"

namespace sepmon::perception {
namespace {

constexpr double kChi2_3_95 = 7.814727903251178;

struct Errors {
  int n = 0, inside = 0;
  double sum = 0.0, nse = 0.0, time_ms = 0.0;
  int frames = 0;
};

// The person of a camera: the detection with most keypoints (the simulator's false people
// have at most 6). Through the JSON text, so the reader is on the path too.
OpenPoseFrame detections(const std::vector<io::OpenPosePerson>& people) {
  OpenPoseReaderConfig config;
  config.model = geometry::PoseModel::kBody25;
  return parseOpenPoseJson(io::openPoseJson(people), config);
}

const OpenPosePerson* mostKeypoints(const OpenPoseFrame& f) {
  const OpenPosePerson* best = nullptr;
  long most = 0;
  for (const OpenPosePerson& p : f.people) {
    const long n = std::count(p.valid2d.begin(), p.valid2d.end(), true);
    if (n > most) most = n, best = &p;
  }
  return most >= 8 ? best : nullptr;
}

TEST(PersonTriangulationTest, TwoSimulatedDepthCamerasGiveCentimetreKeypointsWithHonestCovariance) {
  sim::Scenario scenario = sim::loadScenario(SEPMON_SOURCE_DIR "/data/scenarios/walk_past.yaml");
  sim::Simulator simulator(scenario);
  const io::Rig rig = scenario.rig();
  // The detector's noise model: the simulator draws 1.5 px at confidences around 0.8, so
  // sigma(c) = sigma_px / sqrt(c) with sigma_px = 1.5·sqrt(0.8) gives 1.5 px there. Its
  // depth noise is independent per pixel.
  LiftingConfig lifting;
  lifting.keypoint_noise.sigma_px = 1.5 * std::sqrt(0.8);
  lifting.correlated_depth_noise = false;
  TriangulationConfig no_depth;
  no_depth.use_depth = false;
  PersonTriangulator fused(rig.cameras, simulator.skeleton(), lifting, {});
  PersonTriangulator only2d(rig.cameras, simulator.skeleton(), lifting, no_depth);
  Errors e, e2d;
  HumanObservation out, out2d;
  std::vector<OpenPoseFrame> frames2d(rig.cameras.size());
  std::vector<const OpenPosePerson*> people(rig.cameras.size());
  // The person walks y = 2.2 -> -2.2 m at x = 1.6 m past cameras at (2.4, ±1.9, 2.2): both
  // cameras are 1.5–3 m away while |y| < 0.85 m, frames ≈ 90–130.
  for (long f = 85; f <= 135; ++f) {
    simulator.step(f);
    const sim::SimFrame& sf = simulator.frame();
    for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
      frames2d[c] = detections(sf.people[c]);
      people[c] = mostKeypoints(frames2d[c]);
    }
    const auto t0 = std::chrono::steady_clock::now();
    fused.triangulate(people, sf.depth, out);
    e.time_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++e.frames;
    only2d.triangulate(people, sf.depth, out2d);
    for (std::size_t k = 0; k < sf.keypoints.size(); ++k) {
      bool in_range = true;  // seen by both cameras, 1.5–3 m from each
      for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
        const double d = (sf.keypoints[k] - rig.cameras[c].T_world_camera.translation()).norm();
        in_range = in_range && sf.visible[c][k] && d >= 1.5 && d <= 3.0;
      }
      if (!in_range) continue;
      for (auto [o, acc] : {std::pair{&out, &e}, std::pair{&out2d, &e2d}}) {
        if (!o->valid[k]) continue;
        const Vec3 err = o->p_world[k] - sf.keypoints[k];
        const double nse = err.dot(o->cov[k].ldlt().solve(err));
        ++acc->n;
        acc->sum += err.norm();
        acc->nse += nse;
        acc->inside += nse <= kChi2_3_95 ? 1 : 0;
      }
    }
  }
  // ≈ 40 frames × ~10 keypoints in range ≈ 400 samples: the coverage's SE is ≈ 1.1 %, so
  // 90–99 % is a ±4.5 % (4 SE) band around 95 %.
  ASSERT_GT(e.n, 250);
  const double mpjpe = e.sum / e.n, coverage = static_cast<double>(e.inside) / e.n;
  std::printf(
      "simulated 2 cameras: MPJPE %.1f mm (2D only, its keypoints: %.1f mm, coverage %.3f) over %d "
      "keypoints, coverage %.3f, mean NSE %.2f, %.2f ms per person-frame\n",
      1e3 * mpjpe, 1e3 * e2d.sum / e2d.n, static_cast<double>(e2d.inside) / e2d.n, e.n, coverage,
      e.nse / e.n, e.time_ms / e.frames);
  EXPECT_LE(mpjpe, 0.03);
  EXPECT_GE(coverage, 0.90);
  EXPECT_LE(coverage, 0.99);
}

TEST(PersonTriangulationTest, KnownBoneLengthsPlaceOneCameraJointsHiddenBehindTheirOwnLimb) {
  // approach_and_reach, frames 121–190: the person reaches towards the robot and one camera
  // sees the right elbow only through the forearm and hand in front of it; its depth pixel is
  // the hand's, 0.1–0.3 m in front of the joint. With the true bone lengths (σ 1 cm, what the
  // Type B estimator reports for these segments) the one-camera keypoints that have a
  // multi-view neighbour are checked and placed.
  sim::Scenario scenario =
      sim::loadScenario(SEPMON_SOURCE_DIR "/data/scenarios/approach_and_reach.yaml");
  sim::Simulator simulator(scenario);
  const io::Rig rig = scenario.rig();
  const geometry::Skeleton& skeleton = simulator.skeleton();
  LiftingConfig lifting;
  lifting.keypoint_noise.sigma_px = 1.5 * std::sqrt(0.8);  // as above
  lifting.correlated_depth_noise = false;
  PersonTriangulator plain(rig.cameras, skeleton, lifting, {});
  PersonTriangulator checked(rig.cameras, skeleton, lifting, {});
  HumanObservation a, b;
  std::vector<OpenPoseFrame> frames2d(rig.cameras.size());
  std::vector<const OpenPosePerson*> people(rig.cameras.size());
  Errors before, after;
  int moved = 0, rejected = 0, worst_before_mm = 0, worst_after_mm = 0;
  for (long f = 121; f <= 190; f += 3) {
    simulator.step(f);
    const sim::SimFrame& sf = simulator.frame();
    std::vector<KnownLength> lengths;
    for (const geometry::Segment& s : skeleton.segments())
      if (s.isBone())
        lengths.push_back({s.a, s.b, (sf.keypoints[s.a] - sf.keypoints[s.b]).norm(), 0.01});
    checked.setKnownLengths(lengths);
    for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
      frames2d[c] = detections(sf.people[c]);
      people[c] = mostKeypoints(frames2d[c]);
    }
    plain.triangulate(people, sf.depth, a);
    checked.triangulate(people, sf.depth, b);
    moved += checked.rayConstraintCounts().moved;
    rejected += checked.rayConstraintCounts().rejected;
    for (std::size_t k = 0; k < sf.keypoints.size(); ++k) {
      if (a.source[k] != KeypointSource::kLifted || b.source[k] != KeypointSource::kConstrained)
        continue;
      const Vec3 ea = a.p_world[k] - sf.keypoints[k], eb = b.p_world[k] - sf.keypoints[k];
      const double nse = eb.dot(b.cov[k].ldlt().solve(eb));
      ++before.n, ++after.n;
      before.sum += ea.norm(), after.sum += eb.norm();
      after.inside += nse <= kChi2_3_95 ? 1 : 0;
      worst_before_mm = std::max(worst_before_mm, static_cast<int>(1e3 * ea.norm()));
      worst_after_mm = std::max(worst_after_mm, static_cast<int>(1e3 * eb.norm()));
    }
  }
  std::printf(
      "one-camera keypoints placed by bone lengths: %d (moved %d, rejected %d): MPJPE %.1f mm "
      "(lifted alone %.1f mm), worst %d mm (%d mm), 95 %% ellipsoid coverage %.3f\n",
      after.n, moved, rejected, 1e3 * after.sum / std::max(after.n, 1),
      1e3 * before.sum / std::max(before.n, 1), worst_after_mm, worst_before_mm,
      static_cast<double>(after.inside) / std::max(after.n, 1));
  ASSERT_GE(after.n, 40);  // ≈ 24 frames × 2–4 such keypoints
  ASSERT_GT(moved, 0);     // the hidden elbow is among them
  // Placed on the 2D ray at the bones' crossing: lateral error from the 2D noise (≈ 1 cm at
  // 2.5 m), along the ray σ_L/|cos| — a few cm. The lifts alone err by up to 0.3 m.
  EXPECT_LE(after.sum / after.n, 0.05);
  EXPECT_LT(after.sum, 0.7 * before.sum);
  // Their covariance is honest: with n ≈ 50–100 the coverage's SE is 2–3 %; 0.85 is 4 SE
  // below 0.95.
  EXPECT_GE(static_cast<double>(after.inside) / after.n, 0.85);
}

TEST(PersonTriangulationTest, RejectsMismatchedInputs) {
  const std::vector<Camera> cams(2);
  PersonTriangulator t(cams, geometry::Skeleton::get(geometry::PoseModel::kBody25));
  HumanObservation out;
  EXPECT_THROW(t.triangulate({nullptr}, {}, out), std::invalid_argument);
  OpenPosePerson coco;
  coco.pixel.resize(18);
  coco.confidence.resize(18);
  coco.valid2d.resize(18);
  EXPECT_THROW(t.triangulate({&coco, nullptr}, {}, out), std::invalid_argument);
}

}  // namespace
}  // namespace sepmon::perception
