// The whole monitor per frame (perception → keypoints → Type B → PMU at M = 10^5 → verdict) on
// fixed simulated recordings: each bundled scenario (data/scenarios) simulated once, frames
// kFirst … kFrames − 1 (the person walking up to and reaching into the cell) held in memory
// and replayed in a loop, relabelled as later frames (frame number and times shifted by the
// window's length) so that the monitor sees an ordinary, ever longer recording. Per-stage
// times (Monitor::stageTimes, wall) are reported as counters.
//
//   monitor_bench                          the benchmark (1 and 2 threads per scenario)
//   monitor_bench --rss_frames=N [--rss_scenario=I] [--rss_threads=T]
//       replays scenario I (default 0) for N frames on T threads (default: all) and prints the
//       resident set size (/proc/self/statm) after the first minute of recording time
//       (60 s · fps frames), every further 20 s of recording time, and at the end.
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sepmon/geometry/body_model.hpp"
#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/io/recording.hpp"
#include "sepmon/monitor/monitor.hpp"
#include "sepmon/monitor/monitor_config.hpp"
#include "sepmon/monitor/pmu_engine.hpp"
#include "sepmon/monitor/recording_source.hpp"
#include "sepmon/sim/scenario.hpp"
#include "sepmon/sim/simulator.hpp"

namespace {

namespace geometry = sepmon::geometry;
namespace io = sepmon::io;
namespace monitor = sepmon::monitor;
namespace sim = sepmon::sim;

constexpr long kFrames = 150;  // simulated: 0 … 149 (5 s at 30 fps)
constexpr long kFirst = 60;    // replayed: 60 … 149
constexpr long kTrials = 100000;
const char* const kScenarios[] = {"approach_and_reach", "walk_past", "work_beside"};

// One scenario's recording, simulated on first use, and its replay window in memory.
struct Replay {
  std::string dir;
  std::unique_ptr<io::Recording> recording;
  std::unique_ptr<geometry::RobotModel> model;
  std::vector<monitor::FrameInput> frames;
  std::vector<monitor::PmuInput> pmu_inputs;     // the PMU inputs the monitor formed per frame
  std::unique_ptr<geometry::Skeleton> skeleton;  // theirs (the monitor that made them is gone)
  double window = 0.0;                           // s, the window's length: the time shift per loop
  double fps = 30.0;
};

Replay& replay(int scenario) {
  static std::unique_ptr<Replay> replays[std::size(kScenarios)];
  std::unique_ptr<Replay>& r = replays[scenario];
  if (r) return *r;
  r = std::make_unique<Replay>();
  const std::string name = kScenarios[scenario];
  r->dir = (std::filesystem::temp_directory_path() /
            ("sepmon_monitor_bench_" + name + "_" + std::to_string(::getpid())))
               .string();
  {
    sim::Simulator simulator(
        sim::loadScenario(std::string(SEPMON_SOURCE_DIR) + "/data/scenarios/" + name + ".yaml"));
    simulator.run(r->dir, kFrames, true);
  }
  r->recording = std::make_unique<io::Recording>(io::Recording::open(r->dir));
  const io::Rig& rig = r->recording->rig();
  r->model = std::make_unique<geometry::RobotModel>(geometry::RobotModel::fromUrdfFile(
      rig.robot.urdf, geometry::PackagePath::fromEnvironment(rig.robot.package_path)));
  r->model->setBasePose(rig.robot.T_world_base);
  sepmon::perception::OpenPoseReaderConfig openpose;
  openpose.model = rig.pose_model;
  const monitor::RecordingSource source(*r->recording, openpose);
  for (long i = kFirst; i < kFrames; ++i) {
    r->frames.emplace_back();
    source.read(static_cast<std::size_t>(i), r->frames.back());
  }
  r->fps = rig.fps;
  r->window = static_cast<double>(kFrames - kFirst) / rig.fps;
  std::filesystem::remove_all(r->dir);  // everything needed is in memory
  return *r;
}

monitor::MonitorConfig config();

// The PMU inputs (keypoints with Type A + B covariances, q, σ_q) of every replayed frame with
// a person, as the monitor formed them.
const std::vector<monitor::PmuInput>& pmuInputs(int scenario) {
  Replay& r = replay(scenario);
  if (!r.pmu_inputs.empty()) return r.pmu_inputs;
  monitor::MonitorConfig c = config();
  c.pmu.trials = 1000;  // only the inputs are kept
  monitor::Monitor mon(r.recording->rig(), *r.model, c);
  monitor::FrameRecord record;
  for (const monitor::FrameInput& frame : r.frames) {
    mon.process(frame, record);
    if (record.mc_trials == 0) continue;
    r.pmu_inputs.push_back(mon.keypoints());
    if (!r.skeleton) r.skeleton = std::make_unique<geometry::Skeleton>(*mon.keypoints().skeleton);
    r.pmu_inputs.back().skeleton = r.skeleton.get();
  }
  return r.pmu_inputs;
}

monitor::MonitorConfig config() {
  // The configuration of the simulated cameras' noise (as scripts/validate_all.sh), M = 10^5.
  monitor::MonitorConfig c = monitor::readMonitorConfig(std::string(SEPMON_SOURCE_DIR) +
                                                        "/data/configs/simulated_rig.yaml");
  c.pmu.trials = kTrials;
  return c;
}

// Frame k of the endless replay: window frame k mod n, shifted by ⌊k/n⌋ windows.
void replayFrame(const Replay& r, long k, monitor::FrameInput& out) {
  const long n = static_cast<long>(r.frames.size());
  const monitor::FrameInput& src = r.frames[static_cast<std::size_t>(k % n)];
  const double shift = static_cast<double>(k / n) * r.window;
  out = src;
  out.frame = src.frame + (k / n) * n;
  out.t = src.t + shift;
  for (monitor::CameraInput& cam : out.cameras)
    if (cam.t >= 0.0) cam.t += shift;
}

// Arguments: scenario, threads, fast (1: the monitor's configuration; 0: the baseline in the
// same binary, with every point voxelised and the per-link summaries from all M).
void BM_MonitorFrame(benchmark::State& state) {
  const int scenario = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  // fast: 0 = every point voxelised, per-link summaries from all M (the old path); 1 = the
  // monitor's defaults; 2 = the defaults without the ray skip (the mask applied in the grid).
  const bool fast = state.range(2) != 0;
  Replay* r = nullptr;
  try {
    r = &replay(scenario);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  tbb::task_arena arena(threads);
  monitor::MonitorConfig c = config();
  if (!fast) c.mask_background_cells = false, c.pmu.link_trials = 0;
  if (state.range(2) == 2) c.skip_masked_rays = false;
  monitor::Monitor mon(r->recording->rig(), *r->model, c);
  monitor::FrameInput frame;
  monitor::FrameRecord record;
  long k = 0;
  monitor::StageTimes sum;
  auto process = [&] {
    replayFrame(*r, k++, frame);
    arena.execute([&] { mon.process(frame, record); });
  };
  // Warm-up: the background model's learning frames (a one-off at start-up, not the steady
  // state this measures), then workspaces and tracking.
  while (!mon.backgroundReady() && k < 10 * kFrames) process();
  // The first frame with the model ready builds the background mask and the ray skip's
  // intervals: a one-off, reported apart.
  process();
  const double first_ready_ms = mon.stageTimes().total;
  for (long i = 0; i < 2; ++i) process();
  long pmu_frames = 0;
  double valid = 0.0, masked = 0.0, skipped = 0.0;  // pixels, summed over the frames
  for (auto _ : state) {
    process();
    const monitor::StageTimes& t = mon.stageTimes();
    sum.perception += t.perception;
    sum.keypoints += t.keypoints;
    sum.pmu += t.pmu;
    sum.exact += t.exact;
    sum.total += t.total;
    pmu_frames += record.mc_trials > 0;
    const sepmon::perception::FusedCloud& fused = mon.fusedCloud();
    valid += static_cast<double>(fused.valid_depth_pixels);
    masked += static_cast<double>(fused.masked_points);
    skipped += static_cast<double>(fused.skipped_points);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["scenario"] = scenario;
  state.counters["threads"] = threads;
  state.counters["fast"] = static_cast<double>(state.range(2));
  state.counters["perception_ms"] = sum.perception / n;
  state.counters["keypoints_ms"] = sum.keypoints / n;
  state.counters["pmu_ms"] = sum.pmu / n;
  state.counters["exact_ms"] = sum.exact / n;
  state.counters["total_ms"] = sum.total / n;
  state.counters["pmu_frames"] = static_cast<double>(pmu_frames) / n;  // share with a PMU run
  state.counters["first_ready_ms"] = first_ready_ms;
  state.counters["valid_px"] = valid / n;      // valid depth pixels per frame, both cameras
  state.counters["masked_px"] = masked / n;    // of those, in the grid's masked cells
  state.counters["skipped_px"] = skipped / n;  // of those, never projected (the ray skip)
  state.SetLabel(kScenarios[scenario]);
}

BENCHMARK(BM_MonitorFrame)
    ->ArgNames({"scenario", "threads", "fast"})
    ->ArgsProduct({{0, 1, 2}, {1, 2}, {0, 1, 2}})
    ->Iterations(90)  // one pass over the replay window
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

// The PMU alone on the monitor's inputs of the replayed frames: the fast engine (M = 10^5) and
// the FCL reference (M = 10^3) on the same frames; items/s = trials/s, so the ratio of the two
// items/s is FCL ÷ fast time per trial.
void BM_PmuOnRecording(benchmark::State& state) {
  const int scenario = static_cast<int>(state.range(0));
  const bool fcl = state.range(1) != 0;
  const std::vector<monitor::PmuInput>* inputs = nullptr;
  try {
    inputs = &pmuInputs(scenario);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  if (inputs->empty()) {
    state.SkipWithError("no frame with a person in the replay window");
    return;
  }
  const Replay& r = replay(scenario);
  monitor::PmuOptions options = config().pmu;
  options.engine = fcl ? monitor::PmuEngineKind::kFcl : monitor::PmuEngineKind::kFast;
  options.trials = fcl ? 1000 : kTrials;
  monitor::PmuEngine engine(*r.model, options);
  monitor::PmuResult out;
  tbb::task_arena arena(1);
  std::size_t k = 0;
  double pairs = 0.0, evaluated = 0.0, drawn = 0.0, pairs_global = 0.0, drawn_global = 0.0,
         kept_global = 0.0;
  auto compute = [&] {
    const monitor::PmuInput& in = (*inputs)[k % inputs->size()];
    arena.execute([&] { engine.compute(in, 0.5, k, out); });
    ++k;
  };
  compute();  // warm-up
  for (auto _ : state) {
    compute();
    pairs += out.pairs_kept;
    evaluated += out.pairs_evaluated;
    drawn += out.inputs_sampled;
    pairs_global += out.pairs_kept_global;
    drawn_global += out.inputs_sampled_global;
    kept_global += out.inputs_kept_global;
  }
  const double n = static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations() * options.trials);
  state.counters["frames"] = static_cast<double>(inputs->size());
  state.counters["pairs_kept"] = pairs / n;
  state.counters["pairs_total"] = out.pairs_total;
  state.counters["pairs_evaluated"] = evaluated / n;  // per trial, after the blocks' pruning
  state.counters["inputs_drawn"] = drawn / n;         // in the per-link trials
  state.counters["pairs_kept_global"] = pairs_global / n;
  state.counters["inputs_drawn_global"] = drawn_global / n;  // in the others
  state.counters["inputs_kept_global"] = kept_global / n;    // of their kept pairs
  state.counters["inputs_total"] = out.inputs_total;
  state.SetLabel(std::string(kScenarios[scenario]) + (fcl ? " fcl M=1e3" : " fast M=1e5"));
}

BENCHMARK(BM_PmuOnRecording)
    ->ArgNames({"scenario", "fcl"})
    ->ArgsProduct({{0, 1, 2}, {0, 1}})
    ->Iterations(30)
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

long residentKiB() {
  long pages_total = 0;
  long pages_resident = 0;
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1;
  const int got = std::fscanf(f, "%ld %ld", &pages_total, &pages_resident);
  std::fclose(f);
  return got == 2 ? pages_resident * (::sysconf(_SC_PAGESIZE) / 1024) : -1;
}

int rssRun(long frames, int scenario, int threads) {
  const Replay& r = replay(scenario);
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  monitor::Monitor mon(r.recording->rig(), *r.model, config());
  monitor::FrameInput frame;
  monitor::FrameRecord record;
  const long minute = static_cast<long>(60.0 * r.fps);
  const long report_every = minute / 3;  // every 20 s of recording after the first minute
  long rss_minute = -1;
  const auto start = std::chrono::steady_clock::now();
  std::printf("scenario %s, %ld frames (%.1f min of recording at %.0f fps), M = %ld, %d threads\n",
              kScenarios[scenario], frames, static_cast<double>(frames) / minute, r.fps, kTrials,
              arena.max_concurrency());
  for (long k = 0; k < frames; ++k) {
    replayFrame(r, k, frame);
    arena.execute([&] { mon.process(frame, record); });
    const long done = k + 1;
    if (done == minute || (done > minute && done % report_every == 0) || done == frames) {
      const long rss = residentKiB();
      if (done >= minute && rss_minute < 0) rss_minute = rss;
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf(
          "frame %8ld (%6.1f min recorded, %7.1f s wall): RSS %ld KiB (%+.2f %% of the first "
          "minute)\n",
          done, static_cast<double>(done) / minute, wall, rss,
          rss_minute > 0 ? 100.0 * (rss - rss_minute) / rss_minute : 0.0);
      std::fflush(stdout);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  long rss_frames = 0;
  int rss_scenario = 0;
  int rss_threads = 0;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--rss_frames=", 13) == 0) {
      rss_frames = std::atol(argv[i] + 13);
    } else if (std::strncmp(argv[i], "--rss_threads=", 14) == 0) {
      rss_threads = std::atoi(argv[i] + 14);
    } else if (std::strncmp(argv[i], "--rss_scenario=", 15) == 0) {
      rss_scenario = std::atoi(argv[i] + 15);
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (rss_frames > 0) {
    if (rss_scenario < 0 || rss_scenario >= static_cast<int>(std::size(kScenarios))) {
      std::fprintf(stderr, "--rss_scenario must be 0 … %zu\n", std::size(kScenarios) - 1);
      return 2;
    }
    return rssRun(rss_frames, rss_scenario, rss_threads);
  }
  int rest_argc = static_cast<int>(rest.size());
  benchmark::Initialize(&rest_argc, rest.data());
  if (benchmark::ReportUnrecognizedArguments(rest_argc, rest.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
