// `sepmon monitor REC [--realtime] [--out FILE] [--config FILE]`: the separation monitor on a
// recording, one JSON Lines record per frame (flushed per frame) and a summary at the end.
// `sepmon monitor CAM0.bag CAM1.bag --rig rig.yaml [--joints F]`: the same on RealSense bags.
#include <filesystem>
#include <memory>

#include "bag_input.hpp"
#include "command.hpp"
#include "monitor_run.hpp"
#include "sepmon/common/error.hpp"
#include "sepmon/io/recording.hpp"
#include "sepmon/monitor/recording_source.hpp"

namespace sepmon::app {
namespace {

struct MonitorArgs {
  std::vector<std::string> inputs;  // a recording folder, or one .bag per rig camera
  BagInputArgs bag;
  std::string recording;
  MonitorRunArgs run;
};

int runMonitor(const MonitorArgs& args) {
  const monitor::MonitorConfig config = monitorConfig(args.run);
  const bool bags = isBagPath(args.inputs.front());
  std::unique_ptr<io::Recording> recording;
  std::unique_ptr<monitor::FrameSource> source;
  if (bags) {
    source = openBagSource(args.inputs, args.bag);
  } else {
    if (args.inputs.size() != 1)
      throw InputError("give one recording folder or one .bag per camera", "", -1, "inputs");
    recording = std::make_unique<io::Recording>(io::Recording::open(args.recording));
    perception::OpenPoseReaderConfig openpose;
    openpose.model = recording->rig().pose_model;
    source = std::make_unique<monitor::RecordingSource>(*recording, openpose);
  }
  const std::string out_path =
      !args.run.out.empty()
          ? args.run.out
          : (bags ? args.recording.substr(0, args.recording.size() - 4) + ".monitor"
                  : args.recording) +
                "/monitor.jsonl";
  if (bags && args.run.out.empty())
    std::filesystem::create_directories(std::filesystem::path(out_path).parent_path());
  return runMonitorLoop(*source, config, args.run, out_path,
                        bags ? args.bag.rig : args.recording + "/rig.yaml");
}

const Registration registration{{
    "monitor",
    "Monitor a recording: per-frame PMU of the human-robot distance, verdict, JSON Lines",
    [](CLI::App& sub) {
      auto args = std::make_shared<MonitorArgs>();
      sub.add_option("recording", args->inputs,
                     "recording folder, or one RealSense .bag per rig camera (docs/formats.md)")
          ->required()
          ->check(CLI::ExistingPath);
      addBagOptions(sub, args->bag);
      addMonitorRunOptions(sub, args->run, true);
      return [args] {
        args->recording = args->inputs.front();
        return runMonitor(*args);
      };
    },
}};

}  // namespace
}  // namespace sepmon::app
