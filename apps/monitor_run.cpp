#include "monitor_run.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <thread>

#include "sepmon/common/error.hpp"
#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/monitor/camera_placement.hpp"
#include "sepmon/monitor/fault_injection.hpp"
#include "sepmon/monitor/monitor.hpp"
#include "sepmon/monitor/overlay_view.hpp"
#include "sepmon/monitor/run_summary_json.hpp"

namespace sepmon::app {
namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

void status(const monitor::FrameRecord& r, long done, long total, bool bar) {
  char line[256];
  if (r.has_distance)
    std::snprintf(line, sizeof line, "frame %6ld  d = %.3f ± %.3f m  λ = %.3f m  %-7s", r.frame,
                  r.d, r.hi - r.d, r.lambda, toString(r.verdict));
  else
    std::snprintf(line, sizeof line, "frame %6ld  d =   n/a            λ = %.3f m  %-7s", r.frame,
                  r.lambda, toString(r.verdict));
  std::string progress;
  if (bar && total > 0) {
    const int filled = static_cast<int>(24 * done / total);
    progress = " [" + std::string(static_cast<std::size_t>(filled), '#') +
               std::string(static_cast<std::size_t>(24 - filled), '.') + "] " +
               std::to_string(done) + "/" + std::to_string(total);
  }
  std::fprintf(stderr, "\r%s%s\033[K", line, progress.c_str());
  std::fflush(stderr);
}

}  // namespace

void addMonitorRunOptions(CLI::App& sub, MonitorRunArgs& a, bool view) {
  sub.add_option("--out,-o", a.out, "JSON Lines output (default INPUT/monitor.jsonl)");
  sub.add_option("--config,-c", a.config, "monitor configuration YAML")->check(CLI::ExistingFile);
  sub.add_flag("--realtime", a.realtime,
               "pace frames at their timestamps, drop frames rather than fall behind");
  sub.add_option("--engine", a.engine, "PMU engine: fast (default) or fcl");
  sub.add_option("--trials,-M", a.trials, "Monte Carlo trials per frame");
  sub.add_option("--seed", a.seed, "random seed");
  sub.add_option("--frames", a.frames, "process at most this many frames");
  sub.add_option("--inject", a.inject,
                 "fault injection, e.g. dropout:cam_left:0.1,corrupt:0.01 (docs/safety.md)");
  if (view)
    sub.add_option("--view", a.view,
                   "overlay video (mp4): depth, skeleton with 95 % ellipses, robot, closest "
                   "pair, verdict colour (docs/formats.md)");
  sub.add_option("--save-background", a.save_background,
                 "write the learned static background as an OctoMap .bt (octovis; a later "
                 "run's perception.background_map)");
  sub.add_flag("--quiet,-q", a.quiet, "no status line or summary");
}

monitor::MonitorConfig monitorConfig(const MonitorRunArgs& args) {
  monitor::MonitorConfig config = args.config.empty() ? monitor::defaultMonitorConfig()
                                                      : monitor::readMonitorConfig(args.config);
  if (!args.engine.empty()) {
    try {
      config.pmu.engine = monitor::pmuEngineFromString(args.engine);
    } catch (const std::invalid_argument& e) {
      throw InputError(e.what(), "", -1, "--engine");
    }
  }
  if (args.trials > 0) config.pmu.trials = args.trials;
  if (args.seed >= 0) config.pmu.seed = static_cast<std::uint64_t>(args.seed);
  return config;
}

int runMonitorLoop(const monitor::FrameSource& source, const monitor::MonitorConfig& config,
                   const MonitorRunArgs& args, const std::string& out_path,
                   const std::string& rig_file) {
  const io::Rig& rig = source.rig();
  geometry::RobotModel model = geometry::RobotModel::fromUrdfFile(
      rig.robot.urdf, geometry::PackagePath::fromEnvironment(rig.robot.package_path));
  model.setBasePose(rig.robot.T_world_base);
  monitor::checkCameraPlacement(rig, model, rig_file);
  monitor::FaultInjector injector(args.inject, rig, config.pmu.seed);
  monitor::Monitor mon(rig, model, config);
  std::ofstream out(out_path);
  if (!out) throw InputError("cannot write the results file", out_path);
  std::unique_ptr<monitor::OverlayView> view;
  if (!args.view.empty())
    view = std::make_unique<monitor::OverlayView>(rig.cameras, model, args.view, rig.fps);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  const long total = args.frames > 0 ? std::min<long>(args.frames, static_cast<long>(source.size()))
                                     : static_cast<long>(source.size());
  const bool tty = !args.quiet && isatty(STDERR_FILENO);
  std::vector<monitor::FrameRecord> records;
  records.reserve(static_cast<std::size_t>(total));
  monitor::RunCounters counters;
  monitor::FrameInput frame;
  monitor::FrameRecord record;
  double latency_sum = 0.0;
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  const double t0 = total > 0 ? source.frameTime(0) : 0.0;
  const double period = 1.0 / rig.fps;
  for (long i = 0; i < total && !g_stop; ++i) {
    const double t_frame = source.frameTime(static_cast<std::size_t>(i));
    if (args.realtime) {
      // The frame "arrives" at its timestamp; one that is already a period old is dropped.
      const double now = std::chrono::duration<double>(Clock::now() - start).count();
      const double due = t_frame - t0;
      if (now > due + period) {
        mon.skip(source.frameNumber(static_cast<std::size_t>(i)), t_frame,
                 "dropped: processing behind real time", record);
        ++counters.dropped;
        out << monitor::toJsonLine(record) << '\n' << std::flush;
        records.push_back(record);
        if (view) view->addFrame(record, nullptr, nullptr);
        continue;
      }
      if (due > now) std::this_thread::sleep_for(std::chrono::duration<double>(due - now));
    }
    source.read(static_cast<std::size_t>(i), frame);
    injector.apply(frame);
    bool processed = true;
    try {
      mon.process(frame, record);
    } catch (const std::exception& e) {  // never lose a frame, never crash on one
      processed = false;
      mon.skip(frame.frame, frame.t, std::string("internal error: ") + e.what(), record);
    }
    if (args.realtime && record.latency_ms > config.evidence.max_latency_ms &&
        record.verdict != monitor::Verdict::kUnsafe) {
      record.verdict = monitor::Verdict::kUnknown;
      record.reason = "late: processed in " + std::to_string(record.latency_ms) + " ms";
      record.faults.push_back(record.reason);
    }
    for (const std::string& what : injector.lastInjected()) record.faults.push_back(what);
    ++counters.processed;
    if (!record.faults.empty()) ++counters.faulty;
    latency_sum += record.latency_ms;
    counters.max_latency_ms = std::max(counters.max_latency_ms, record.latency_ms);
    out << monitor::toJsonLine(record) << '\n' << std::flush;
    records.push_back(record);
    if (view) view->addFrame(record, &frame, processed ? &mon.keypoints() : nullptr);
    if (tty) status(record, i + 1, total, !args.realtime);
  }
  if (tty) std::fprintf(stderr, "\n");
  counters.interrupted = g_stop;
  counters.mean_latency_ms = counters.processed ? latency_sum / counters.processed : 0.0;
  const monitor::RunSummary summary = monitor::summarizeRun(records, rig.fps);
  const std::string summary_text = monitor::summaryJson(summary, counters);
  std::ofstream(out_path + ".summary.json") << summary_text << '\n';
  if (!args.save_background.empty()) {
    if (!mon.backgroundReady()) {
      std::cerr << "sepmon: --save-background " << args.save_background
                << ": the background was not learned (fewer frames than "
                << config.background.learning_frames << ")\n";
      return 1;
    }
    mon.saveBackground(args.save_background);
  }
  if (!args.quiet) {
    std::cout << "frames " << summary.frames << ": SAFE " << summary.safe << ", WARNING "
              << summary.warning << ", UNSAFE " << summary.unsafe << ", UNKNOWN " << summary.unknown
              << (counters.dropped ? " (dropped " : "")
              << (counters.dropped ? std::to_string(counters.dropped) + ")" : "") << "\n"
              << "min d " << summary.min_d << " m, mean u(d) " << summary.mean_u * 1000
              << " mm, latency mean " << counters.mean_latency_ms << " ms max "
              << counters.max_latency_ms << " ms\n"
              << "results: " << out_path << "\nsummary: " << out_path << ".summary.json\n";
    if (!args.save_background.empty()) std::cout << "background: " << args.save_background << "\n";
    if (view) std::cout << "view: " << args.view << " (" << view->framesWritten() << " frames)\n";
    if (counters.interrupted) std::cout << "interrupted: the results hold every frame processed\n";
  }
  return 0;
}

}  // namespace sepmon::app
