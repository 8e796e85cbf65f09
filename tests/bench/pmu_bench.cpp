// The PMU of the human–robot distance: the fast engine against the FCL reference on the same
// frames, in one binary. UR10e (data/robots/ur10e/ur10e.urdf), a BODY_25 person near the robot
// at three fixed poses, M = 10^5 for the fast engine, M = 10^3 for FCL (its per-trial time is
// what the ratio compares), 1 and 2 threads. After the table, the ratios per scene and thread
// count: FCL time per trial ÷ fast time per trial.
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "../unit/monitor/pmu_test_support.hpp"  // the frames, shared with the unit tests
#include "sepmon/geometry/body_model.hpp"
#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/monitor/pmu_engine.hpp"
#include "sepmon/monitor/pmu_sampler.hpp"
#include "sepmon/monitor/pmu_statistics.hpp"
#include "sepmon/uncertainty/random_stream.hpp"
#include "sepmon/uncertainty/sample_statistics.hpp"

namespace {

namespace geometry = sepmon::geometry;
namespace monitor = sepmon::monitor;

constexpr long kFastTrials = 100000;
constexpr long kFclTrials = 1000;
constexpr long kLinkTrials = 10000;

const geometry::RobotModel& ur10e() {
  static const geometry::RobotModel model = sepmon::monitor::test::ur10e();
  return model;
}

// Engine modes: fast with per-link summaries from all M, fast with per-link summaries from
// the first 10^4 trials (the global minimum from all M), and the FCL reference.
enum Mode { kFastPerLink = 0, kFastLink1e4 = 1, kFcl = 2 };

void BM_Pmu(benchmark::State& state) {
  const int scene_index = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const auto mode = static_cast<Mode>(state.range(2));
  monitor::PmuOptions options;
  options.engine = mode == kFcl ? monitor::PmuEngineKind::kFcl : monitor::PmuEngineKind::kFast;
  options.trials = mode == kFcl ? kFclTrials : kFastTrials;
  options.link_trials = mode == kFastLink1e4 ? kLinkTrials : 0;
  const geometry::RobotModel* model = nullptr;
  try {
    model = &ur10e();
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  monitor::PmuEngine engine(*model, options);
  const monitor::PmuInput in = sepmon::monitor::test::ur10eScene(scene_index);
  monitor::PmuResult out;
  tbb::task_arena arena(threads);
  std::uint64_t frame = 0;
  arena.execute([&] { engine.compute(in, 0.1, frame++, out); });  // warm-up: workspaces
  for (auto _ : state) {
    arena.execute([&] { engine.compute(in, 0.1, frame++, out); });
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * options.trials);
  state.counters["scene"] = scene_index;
  state.counters["threads"] = threads;
  state.counters["mode"] = mode;
  state.counters["trials"] = static_cast<double>(options.trials);
  state.counters["d_mm"] = 1e3 * out.global.nominal;
  state.counters["u_mm"] = 1e3 * out.global.u;
  state.counters["pairs"] = mode == kFastLink1e4 ? out.pairs_kept_global : out.pairs_kept;
  state.counters["evaluated"] = out.pairs_evaluated;  // per trial, after the blocks' pruning
  state.counters["inputs"] = mode == kFastLink1e4 ? out.inputs_sampled_global : out.inputs_sampled;
}

BENCHMARK(BM_Pmu)
    ->ArgNames({"scene", "threads", "mode"})
    ->ArgsProduct({{0, 1, 2}, {1, 2}, {kFastPerLink, kFastLink1e4, kFcl}})
    ->UseRealTime()
    ->MeasureProcessCPUTime()  // CPU of all threads: the cost, whatever else runs on the machine
    ->Unit(benchmark::kMillisecond);

// The PMU's batched normals (pmu::drawSlotNormals: Philox4x32 lanes, one 32-bit word per normal
// through the vectorised float32 quantile) against the scalar
// RandomStream::normal() (Philox4x64, 128 layers) of the generic Monte Carlo engine: n normals
// for each trial of one slot in blocks of 256 trials, as a frame draws a keypoint or the joints.
void BM_SlotNormals(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  constexpr int kBlock = 256;
  std::vector<double> out(static_cast<std::size_t>(n) * kBlock);
  std::vector<std::uint64_t> words(
      static_cast<std::size_t>(sepmon::monitor::pmu::slotWordsSize(n, kBlock)));
  std::uint64_t t0 = 0;
  for (auto _ : state) {
    sepmon::monitor::pmu::drawSlotNormals(1, 7, 3, n, t0, kBlock, out.data(), kBlock, words.data());
    t0 += kBlock;
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n * kBlock);
}
BENCHMARK(BM_SlotNormals)->Arg(3)->Arg(6);

void BM_RandomStreamNormals(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  constexpr int kBlock = 256;
  std::vector<double> out(static_cast<std::size_t>(n) * kBlock);
  std::uint64_t t0 = 0;
  for (auto _ : state) {
    for (int i = 0; i < kBlock; ++i) {
      sepmon::uncertainty::RandomStream rng(1, 7, t0 + static_cast<std::uint64_t>(i));
      for (int j = 0; j < n; ++j) out[static_cast<std::size_t>(j) * kBlock + i] = rng.normal();
    }
    t0 += kBlock;
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n * kBlock);
}
BENCHMARK(BM_RandomStreamNormals)->Arg(3)->Arg(6);

// The summary of M distance samples (mean, u, the symmetric and the shortest 95 % interval,
// P(d <= lambda)): the engine's partial ordering (arg 1) against the uncertainty library's
// full sort (arg 0), on the same skewed samples. M: 10^5 (global) and 10^4 (per link).
void BM_SummarizeDistance(benchmark::State& state) {
  const long m = state.range(0);
  const bool partial = state.range(1) != 0;
  std::mt19937_64 gen(7);
  std::gamma_distribution<double> g(3.0, 0.01);
  std::vector<double> source(static_cast<std::size_t>(m)), work;
  for (double& x : source) x = 0.2 + g(gen);
  for (auto _ : state) {
    work = source;
    if (partial) {
      benchmark::DoNotOptimize(monitor::pmu::summarizeDistance(work.data(), m, 0.95, 0.21, 0.2));
    } else {
      sepmon::uncertainty::SummaryOptions options;
      options.lambda = 0.21;
      benchmark::DoNotOptimize(sepmon::uncertainty::summarizeSamples(
          Eigen::Map<Eigen::VectorXd>(work.data(), m), options));
    }
  }
}
BENCHMARK(BM_SummarizeDistance)
    ->ArgNames({"M", "partial"})
    ->ArgsProduct({{10000, 100000}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

// Prints the console table, then FCL ÷ fast time per trial for every scene and thread count.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      // With --benchmark_repetitions the median aggregate is used, else the single run.
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (run.run_type == Run::RT_Aggregate && !median) continue;
      if (run.error_occurred || run.counters.count("scene") == 0) continue;  // not BM_Pmu
      const auto at = [&](const char* name) { return run.counters.at(name).value; };
      const double per_trial = run.GetAdjustedRealTime() /
                               benchmark::GetTimeUnitMultiplier(run.time_unit) / at("trials");
      const auto key =
          std::make_tuple(static_cast<int>(at("scene")), static_cast<int>(at("threads")));
      const int mode = static_cast<int>(at("mode"));
      per_trial_[key][mode] = per_trial;
      cpu_per_trial_[key][mode] =
          run.GetAdjustedCPUTime() / benchmark::GetTimeUnitMultiplier(run.time_unit) / at("trials");
      frame_ms_[key][mode] =
          run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit) * 1e3;
    }
    ConsoleReporter::ReportRuns(runs);
  }

  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf(
        "\nscene threads | fast ms/frame, M=1e5 (per-link all / 1e4) | FCL ms/frame, M=1e3 | "
        "FCL/fast per trial, wall (per-link all / 1e4) | same, CPU of all threads\n");
    for (const auto& [key, modes] : per_trial_) {
      if (modes.count(kFcl) == 0) continue;
      const auto& ms = frame_ms_[key];
      const auto& cpu = cpu_per_trial_[key];
      auto ratio = [&](const std::map<int, double>& t, int mode) {
        return t.count(mode) && t.count(kFcl) ? t.at(kFcl) / t.at(mode) : NAN;
      };
      auto frame = [&](int mode) { return ms.count(mode) ? ms.at(mode) : NAN; };
      std::printf("%5d %7d | %8.2f / %8.2f | %8.2f | %6.0f / %6.0f | %6.0f / %6.0f\n",
                  std::get<0>(key), std::get<1>(key), frame(kFastPerLink), frame(kFastLink1e4),
                  frame(kFcl), ratio(modes, kFastPerLink), ratio(modes, kFastLink1e4),
                  ratio(cpu, kFastPerLink), ratio(cpu, kFastLink1e4));
    }
  }

 private:
  std::map<std::tuple<int, int>, std::map<int, double>> per_trial_, cpu_per_trial_, frame_ms_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
