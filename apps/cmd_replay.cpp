// `sepmon replay DIR [--out FILE] [--config FILE] [--realtime] [--inject ...]`: the separation
// monitor on a PCD sequence folder (docs/formats.md, ## PCD sequence input). Keypoints from
// the sequence's OpenPose files when it has them, else from the skeleton fitter on the cloud.
#include <memory>
#include <string>

#include "command.hpp"
#include "monitor_run.hpp"
#include "sepmon/io/rig.hpp"
#include "sepmon/monitor/pcd_source.hpp"

namespace sepmon::app {
namespace {

struct ReplayArgs {
  std::string dir;
  MonitorRunArgs run;
};

int runReplay(const ReplayArgs& args) {
  const monitor::MonitorConfig config = monitorConfig(args.run);
  const std::string rig_file = args.dir + "/rig.yaml";
  perception::OpenPoseReaderConfig openpose;  // OpenPose files in the rig's pose model
  openpose.model = io::readRig(rig_file).pose_model;
  const monitor::PcdSource source(args.dir, openpose);
  const std::string out_path = args.run.out.empty() ? args.dir + "/monitor.jsonl" : args.run.out;
  return runMonitorLoop(source, config, args.run, out_path, rig_file);
}

const Registration registration{{
    "replay",
    "Monitor a PCD sequence folder (skeleton fitter when it has no keypoint files)",
    [](CLI::App& sub) {
      auto args = std::make_shared<ReplayArgs>();
      sub.add_option("dir", args->dir,
                     "PCD sequence folder: rig.yaml, frames.csv, clouds/, robot/joint_states.csv "
                     "(docs/formats.md)")
          ->required()
          ->check(CLI::ExistingDirectory);
      addMonitorRunOptions(sub, args->run, false);
      return [args] { return runReplay(*args); };
    },
}};

}  // namespace
}  // namespace sepmon::app
