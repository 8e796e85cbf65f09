// `sepmon convert CAM0.bag CAM1.bag --rig rig.yaml [--joints F] --out DIR`: RealSense bags
// (one per camera) to the project's recording folder (docs/formats.md, ## Recording).
#include <filesystem>
#include <iostream>
#include <memory>

#include "bag_input.hpp"
#include "command.hpp"
#include "sepmon/io/recording.hpp"

namespace sepmon::app {
namespace {

struct ConvertArgs {
  std::vector<std::string> bags;
  std::string out;
  bool overwrite = false;
  BagInputArgs bag;
};

int runConvert(const ConvertArgs& args) {
  for (const std::string& b : args.bags)
    if (!isBagPath(b)) throw InputError("convert reads .bag files", b, -1, "input");
  const auto source = openBagSource(args.bags, args.bag);
  const io::JointStates& joints = source->jointStates();
  if (joints.empty())
    throw InputError("a recording needs joint states: give --joints CSV or --joints-topic", "", -1,
                     "--joints");
  io::RecordingWriter writer(args.out, source->rig(), joints.names(), args.overwrite);
  for (std::size_t k = 0; k < joints.size(); ++k)
    writer.addJointState(joints.time(k), joints.sample(k));
  monitor::FrameInput frame;
  long dropouts = 0;
  for (std::size_t i = 0; i < source->size(); ++i) {
    source->read(i, frame);
    io::FrameRecord row;
    row.frame = frame.frame;
    row.t = frame.t;
    for (std::size_t c = 0; c < frame.cameras.size(); ++c) {
      const monitor::CameraInput& cam = frame.cameras[c];
      // A dropout keeps the frame's own time: its depth PNG is absent (the reader's fault).
      row.t_camera.push_back(cam.t >= 0 ? cam.t : frame.t);
      if (cam.depth_ok)
        writer.writeDepth(frame.frame, static_cast<int>(c), cam.depth);
      else
        ++dropouts;
    }
    writer.addFrame(row);
  }
  std::cout << "converted " << source->size() << " frames (" << dropouts << " camera dropouts) to "
            << args.out << "\n";
  return 0;
}

const Registration registration{{
    "convert",
    "Convert RealSense bags (one per camera) to a recording folder",
    [](CLI::App& sub) {
      auto args = std::make_shared<ConvertArgs>();
      sub.add_option("bags", args->bags, "one .bag per rig camera, in rig order")
          ->required()
          ->check(CLI::ExistingFile);
      sub.add_option("--out,-o", args->out, "recording folder to write")->required();
      sub.add_flag("--overwrite", args->overwrite, "write into an existing folder");
      addBagOptions(sub, args->bag);
      return [args] { return runConvert(*args); };
    },
}};

}  // namespace
}  // namespace sepmon::app
