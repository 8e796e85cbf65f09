#pragma once
// The monitor's run loop, shared by `sepmon monitor` (recordings, bags) and `sepmon replay`
// (PCD sequences): configuration from the common options, camera placement check, optional
// fault injection and overlay video, real-time pacing with drops, JSON Lines flushed per
// frame, live status, SIGINT/SIGTERM, and the summary.
#include <CLI/CLI.hpp>
#include <string>

#include "sepmon/monitor/frame_source.hpp"
#include "sepmon/monitor/monitor_config.hpp"

namespace sepmon::app {

struct MonitorRunArgs {
  std::string out;
  std::string config;
  std::string engine;
  std::string inject;
  std::string view;             // overlay video (mp4), "" = none
  std::string save_background;  // OctoMap .bt of the learned background, "" = none
  long trials = 0;
  long frames = 0;
  long seed = -1;
  bool realtime = false;
  bool quiet = false;
};

/// Adds --out, --config, --realtime, --engine, --trials, --seed, --frames, --inject,
/// --save-background, --quiet and (with `view`) --view to `sub`.
void addMonitorRunOptions(CLI::App& sub, MonitorRunArgs& args, bool view);
/// The monitor configuration of --config (or the defaults) with --engine, --trials, --seed.
/// Throws sepmon::InputError naming the option on a bad value.
monitor::MonitorConfig monitorConfig(const MonitorRunArgs& args);
/// Runs the monitor over `source` into `out_path` (+ ".summary.json"); `rig_file` names the
/// rig in placement errors. Returns the exit code.
int runMonitorLoop(const monitor::FrameSource& source, const monitor::MonitorConfig& config,
                   const MonitorRunArgs& args, const std::string& out_path,
                   const std::string& rig_file);

}  // namespace sepmon::app
