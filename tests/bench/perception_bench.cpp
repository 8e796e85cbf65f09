// Per-stage cost of perception on one frame of the bundled approach_and_reach scenario (two
// 848x480 depth cameras, UR10e, the person reaching into the workspace): fusion with crop and
// voxel grid (sepmon's grid and pcl::VoxelGrid on the same input), robot self-filter,
// background removal, clustering (sepmon's grid and pcl::EuclideanClusterExtraction), d_cloud
// (without and with the occlusion term) and the whole chain, in the monitor's order. Wall
// time is the measure (fusion runs the cameras in parallel); CPU time is the whole process's.
#include <benchmark/benchmark.h>

#include <memory>

#include "sepmon/perception/background_model.hpp"
#include "sepmon/perception/cloud_distance.hpp"
#include "sepmon/perception/cloud_fusion.hpp"
#include "sepmon/perception/human_clusters.hpp"
#include "sepmon/perception/robot_self_filter.hpp"
#include "sepmon/sim/scenario.hpp"
#include "sepmon/sim/simulator.hpp"

namespace sepmon::perception {
namespace {

constexpr double kVoxel = 0.02;      // m
constexpr long kFrame = 114;         // t = 3.8 s: the right hand held in the robot's workspace
constexpr int kLearningFrames = 30;  // empty cell, one frame in 10 over the robot's cycle

// The cell in front of the back wall (world frame).
const Aabb kCell{Vec3(-1.45, -2.5, -0.2), Vec3(3.0, 2.5, 2.5)};

struct Inputs {
  sim::Scenario scenario;
  std::unique_ptr<sim::Simulator> sim;
  std::vector<Camera> cameras;
  std::vector<cv::Mat> depth;
  std::vector<cv::Mat> seed_depth;  // the first frame after learning: seeds the ray skip
  std::unique_ptr<geometry::RobotState> state;
  std::unique_ptr<BackgroundModel> background;
  PointCloud cropped, fused, self_filtered, foreground;
  PointCloud foreground_raw;  // the same without the voxel grid (every depth pixel)
  ClusterResult clusters;

  Inputs()
      : scenario(sim::loadScenario(SEPMON_SOURCE_DIR "/data/scenarios/approach_and_reach.yaml")) {
    for (const sim::SimCamera& c : scenario.cameras) cameras.push_back(c.camera);
    // Background from the empty cell.
    sim::Scenario empty = scenario;
    empty.human.present = false;
    sim::Simulator learner(empty);
    geometry::RobotState learn_state(learner.robot());
    CloudFuser fuser(cameras, FilterConfig{kCell, kVoxel});
    RobotSelfFilter filter(learner.robot());
    BackgroundConfig config;
    config.learning_frames = kLearningFrames;
    background = std::make_unique<BackgroundModel>(config, cameras);
    FusedCloud out;
    for (int f = 0; f < kLearningFrames; ++f) {
      learner.step(10 * f);
      geometry::forwardKinematics(learner.robot(), learn_state, learner.frame().q);
      fuser.fuse(learner.frame().depth, out);
      filter.apply(learn_state, out.cloud);
      background->learn(out.cloud);
    }
    // The measured frame.
    sim = std::make_unique<sim::Simulator>(scenario);
    sim->step(kLearningFrames);
    for (const cv::Mat& d : sim->frame().depth) seed_depth.push_back(d.clone());
    sim->step(kFrame);
    depth = sim->frame().depth;
    state = std::make_unique<geometry::RobotState>(sim->robot());
    geometry::forwardKinematics(sim->robot(), *state, sim->frame().q);
    CloudFuser crop_only(cameras, FilterConfig{kCell, 0.0});
    crop_only.fuse(depth, out);
    cropped = out.cloud;
    fuser.fuse(depth, out);
    fused = out.cloud;
    self_filtered = fused;
    RobotSelfFilter(sim->robot()).apply(*state, self_filtered);
    background->removeBackground(self_filtered, foreground);
    HumanClusterer().extract(foreground, clusters);
    PointCloud raw = cropped;
    RobotSelfFilter(sim->robot()).apply(*state, raw);
    background->removeBackground(raw, foreground_raw);
  }
};

Inputs& inputs() {
  static Inputs in;
  return in;
}

void report(benchmark::State& st, std::size_t in, std::size_t out) {
  st.counters["points_in"] = static_cast<double>(in);
  st.counters["points_out"] = static_cast<double>(out);
}

void BM_DepthToCloudCrop(benchmark::State& st) {
  Inputs& in = inputs();
  CloudFuser fuser(in.cameras, FilterConfig{kCell, 0.0});
  FusedCloud out;
  for (auto _ : st) {
    fuser.fuse(in.depth, out);
    benchmark::DoNotOptimize(out.cloud.xyz.data());
  }
  report(st, out.valid_depth_pixels, out.cloud.size());
}

// Leaf sizes in mm as the benchmark argument.
double leafOf(const benchmark::State& st) { return 1e-3 * static_cast<double>(st.range(0)); }

// The mask of the monitor once its background is ready. mask: 0 none; 1 the grid skips the
// cells the background removes anyway; 2 also the ray skip, its intervals seeded (as in the
// monitor) by the first frame after learning, 84 frames (2.8 s) before the measured one;
// 3 the same with the person's cells kept (the monitor's keep box: the box of the tracked
// body, here the true one), so the pixels whose rays reach it are projected and tested.
void setUpMask(int mode, Inputs& in, double leaf, CellMask& mask, CloudFuser& fuser) {
  if (mode == 0) return;
  in.background->backgroundCells(leaf, mask);
  fuser.setMask(&mask);
  fuser.setRaySkip(mode >= 2);
  FusedCloud seed;
  if (mode >= 2) fuser.fuse(in.seed_depth, seed);
  if (mode == 3) mask.keepBox(*boundingBox(in.sim->frame().capsules));
}

// The 6 ms budget stage. Arguments: leaf (mm), mask (above).
void BM_FusedFilteredCloud(benchmark::State& st) {
  Inputs& in = inputs();
  CloudFuser fuser(in.cameras, FilterConfig{kCell, leafOf(st)});
  CellMask mask;
  setUpMask(static_cast<int>(st.range(1)), in, leafOf(st), mask, fuser);
  FusedCloud out;
  for (auto _ : st) {
    fuser.fuse(in.depth, out);
    benchmark::DoNotOptimize(out.cloud.xyz.data());
  }
  report(st, out.valid_depth_pixels, out.cloud.size());
  st.counters["masked_points"] = static_cast<double>(out.masked_points);
  st.counters["skipped_points"] = static_cast<double>(out.skipped_points);
}

// The ray skip's one-off set-up: the intervals of every pixel, checked raw depth by raw depth
// (on the first frame fused with the mask), with that frame's fusion.
void BM_RaySkipBuild(benchmark::State& st) {
  Inputs& in = inputs();
  CellMask mask;
  in.background->backgroundCells(kVoxel, mask);
  FusedCloud out;
  for (auto _ : st) {
    CloudFuser fuser(in.cameras, FilterConfig{kCell, kVoxel});
    fuser.setMask(&mask);
    fuser.fuse(in.seed_depth, out);
    benchmark::DoNotOptimize(out.cloud.xyz.data());
  }
  st.counters["skipped_points"] = static_cast<double>(out.skipped_points);
}

void BM_VoxelGridSepmon(benchmark::State& st) {
  Inputs& in = inputs();
  VoxelGrid grid(leafOf(st));
  PointCloud out;
  for (auto _ : st) {
    grid.filter(in.cropped, out);
    benchmark::DoNotOptimize(out.xyz.data());
  }
  report(st, in.cropped.size(), out.size());
}

void BM_VoxelGridPcl(benchmark::State& st) {  // includes the copy to and from pcl::PointCloud
  Inputs& in = inputs();
  PointCloud out;
  for (auto _ : st) {
    voxelGridPclReference(in.cropped, leafOf(st), out);
    benchmark::DoNotOptimize(out.xyz.data());
  }
  report(st, in.cropped.size(), out.size());
}

void selfFilter(benchmark::State& st, SelfFilterGeometry geometry) {
  Inputs& in = inputs();
  RobotSelfFilter filter(in.sim->robot(), {0.1, geometry});
  PointCloud cloud = in.fused;
  std::size_t removed = 0;
  for (auto _ : st) {
    st.PauseTiming();
    cloud.xyz.assign(in.fused.xyz.begin(), in.fused.xyz.end());
    cloud.camera.assign(in.fused.camera.begin(), in.fused.camera.end());
    st.ResumeTiming();
    removed = filter.apply(*in.state, cloud);
  }
  report(st, in.fused.size(), in.fused.size() - removed);
}
// The one-off build of the voxel grid's background mask (when the model becomes ready).
void BM_BackgroundCells(benchmark::State& st) {
  Inputs& in = inputs();
  CellMask mask;
  for (auto _ : st) {
    in.background->backgroundCells(kVoxel, mask);
    benchmark::DoNotOptimize(mask.bits.data());
  }
  st.counters["cells"] = static_cast<double>(mask.dims[0]) * mask.dims[1] * mask.dims[2];
  st.counters["masked_cells"] = static_cast<double>(mask.count());
}
void BM_SelfFilterCapsules(benchmark::State& st) { selfFilter(st, SelfFilterGeometry::kCapsules); }
void BM_SelfFilterExact(benchmark::State& st) { selfFilter(st, SelfFilterGeometry::kExact); }

void BM_BackgroundRemoval(benchmark::State& st) {
  Inputs& in = inputs();
  PointCloud out;
  for (auto _ : st) {
    in.background->removeBackground(in.self_filtered, out);
    benchmark::DoNotOptimize(out.xyz.data());
  }
  report(st, in.self_filtered.size(), out.size());
}

// Argument 1: the foreground without the voxel grid (a dense cloud; cells hold many points).
const PointCloud& clusteringInput(const benchmark::State& st) {
  return st.range(0) ? inputs().foreground_raw : inputs().foreground;
}

void BM_Clustering(benchmark::State& st) {
  const PointCloud& foreground = clusteringInput(st);
  HumanClusterer clusterer;
  ClusterResult out;
  for (auto _ : st) clusterer.extract(foreground, out);
  report(st, foreground.size(), out.human.size());
  st.counters["clusters"] = static_cast<double>(out.clusters.size());
}

void BM_ClusteringPcl(benchmark::State& st) {
  const PointCloud& foreground = clusteringInput(st);
  const ClusterConfig config;
  std::size_t clusters = 0;
  for (auto _ : st)
    clusters =
        euclideanClustersPclReference(foreground, config.tolerance, config.min_points).size();
  report(st, foreground.size(), 0);
  st.counters["clusters"] = static_cast<double>(clusters);
}

// Without views: the visible points only (as the monitor calls it today); with views: the
// space hidden behind them counts too (the conservative d_cloud of the acceptance test).
void cloudDistance(benchmark::State& st, bool occlusion) {
  Inputs& in = inputs();
  CloudDistance distance(in.sim->robot());
  CloudDistanceResult out;
  const DepthViews views{&in.cameras, &in.depth};
  for (auto _ : st)
    distance.compute(*in.state, in.clusters.objects, out, occlusion ? &views : nullptr);
  report(st, in.clusters.objects.size(), out.exact_evaluations);
  st.counters["d_visible_mm"] = 1000.0 * out.d_visible;
  st.counters["d_cloud_mm"] = 1000.0 * out.d_cloud;
  st.counters["d_true_mm"] = 1000.0 * in.sim->frame().distance.distance;
}
void BM_CloudDistance(benchmark::State& st) { cloudDistance(st, false); }
void BM_CloudDistanceOcclusion(benchmark::State& st) { cloudDistance(st, true); }

// Argument 1: the voxel grid skips the cells the background removes anyway (the monitor's
// way, BackgroundModel::backgroundCells; the same foreground); 0: it grids every point.
void BM_PerceptionFrame(benchmark::State& st) {
  Inputs& in = inputs();
  CloudFuser fuser(in.cameras, FilterConfig{kCell, kVoxel});
  CellMask mask;
  setUpMask(static_cast<int>(st.range(0)), in, kVoxel, mask, fuser);
  RobotSelfFilter filter(in.sim->robot());
  HumanClusterer clusterer;
  CloudDistance distance(in.sim->robot());
  FusedCloud fused;
  PointCloud foreground;
  ClusterResult clusters;
  CloudDistanceResult result;
  const DepthViews views{&in.cameras, &in.depth};
  for (auto _ : st) {
    fuser.fuse(in.depth, fused);
    filter.apply(*in.state, fused.cloud);
    in.background->removeBackground(fused.cloud, foreground);
    clusterer.extract(foreground, clusters);
    distance.compute(*in.state, clusters.objects, result, &views);
    benchmark::DoNotOptimize(result.d_cloud);
  }
  report(st, fused.valid_depth_pixels, clusters.human.size());
  st.counters["masked_points"] = static_cast<double>(fused.masked_points);
  st.counters["skipped_points"] = static_cast<double>(fused.skipped_points);
}

#define SEPMON_PERCEPTION_BENCH(fn)   \
  BENCHMARK(fn)                       \
      ->Unit(benchmark::kMillisecond) \
      ->UseRealTime()                 \
      ->MeasureProcessCPUTime()       \
      ->Repetitions(15)               \
      ->ReportAggregatesOnly(true)
SEPMON_PERCEPTION_BENCH(BM_DepthToCloudCrop);
SEPMON_PERCEPTION_BENCH(BM_FusedFilteredCloud)
    ->ArgNames({"leaf", "mask"})
    ->ArgsProduct({{20, 30, 50}, {0, 1, 2, 3}});
SEPMON_PERCEPTION_BENCH(BM_RaySkipBuild);
SEPMON_PERCEPTION_BENCH(BM_VoxelGridSepmon)->Arg(20)->Arg(30)->Arg(50);
SEPMON_PERCEPTION_BENCH(BM_VoxelGridPcl)->Arg(20)->Arg(30)->Arg(50);
SEPMON_PERCEPTION_BENCH(BM_BackgroundCells);
SEPMON_PERCEPTION_BENCH(BM_SelfFilterCapsules);
SEPMON_PERCEPTION_BENCH(BM_SelfFilterExact);
SEPMON_PERCEPTION_BENCH(BM_BackgroundRemoval);
SEPMON_PERCEPTION_BENCH(BM_Clustering)->Arg(0)->Arg(1);
SEPMON_PERCEPTION_BENCH(BM_ClusteringPcl)->Arg(0)->Arg(1);
SEPMON_PERCEPTION_BENCH(BM_CloudDistance);
SEPMON_PERCEPTION_BENCH(BM_CloudDistanceOcclusion);
SEPMON_PERCEPTION_BENCH(BM_PerceptionFrame)->ArgName("mask")->DenseRange(0, 3);

}  // namespace
}  // namespace sepmon::perception

BENCHMARK_MAIN();
