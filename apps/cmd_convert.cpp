// `sepmon convert CAM0.bag CAM1.bag --rig rig.yaml [--joints F] --out DIR`: RealSense bags
// (one per camera) to the project's recording folder (docs/formats.md, ## Recording).
// `sepmon convert REC --to-pcd DIR [--per-camera] [--format F]`: a recording to a PCD sequence
// (docs/formats.md, ## PCD sequence input) that `sepmon replay` reads.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "bag_input.hpp"
#include "command.hpp"
#include "sepmon/io/recording.hpp"
#include "sepmon/io/rig.hpp"
#include "sepmon/monitor/monitor_config.hpp"
#include "sepmon/perception/cloud_fusion.hpp"
#include "sepmon/perception/pcd_reader.hpp"

namespace sepmon::app {
namespace {

struct ConvertArgs {
  std::vector<std::string> bags;
  std::string out;
  bool overwrite = false;
  BagInputArgs bag;
  std::string to_pcd;  // PCD sequence folder ("" = bags to a recording)
  bool per_camera = false;
  std::string format = "binary_compressed";
  std::string config;  // monitor configuration: the crop box and voxel grid of the clouds
};

perception::PcdFormat pcdFormat(const std::string& name) {
  if (name == "binary_compressed") return perception::PcdFormat::kBinaryCompressed;
  if (name == "binary") return perception::PcdFormat::kBinary;
  if (name == "ascii") return perception::PcdFormat::kAscii;
  throw InputError("must be binary_compressed, binary or ascii, got '" + name + "'", "", -1,
                   "--format");
}

std::string cloudPath(const std::string& dir, const std::string& camera, long frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%06ld.pcd", frame);
  return dir + "/clouds/" + (camera.empty() ? "" : camera + "/") + name;
}

// The recording's fused world-frame clouds (fused layout: the monitor's crop and voxel grid;
// a frame with a camera dropout gets no file, so that the replay sees the gap) or each
// camera's organised camera-frame cloud, plus the recording's other files copied.
int runToPcd(const ConvertArgs& args) {
  namespace fs = std::filesystem;
  if (args.bags.size() != 1 || isBagPath(args.bags.front()))
    throw InputError("--to-pcd converts one recording folder", "", -1, "input");
  const std::string& rec_dir = args.bags.front();
  const io::Recording rec = io::Recording::open(rec_dir);
  const perception::PcdFormat format = pcdFormat(args.format);
  const monitor::MonitorConfig config = args.config.empty()
                                            ? monitor::defaultMonitorConfig()
                                            : monitor::readMonitorConfig(args.config);
  const std::string& dir = args.to_pcd;
  if (fs::exists(dir) && !fs::is_empty(dir) && !args.overwrite)
    throw InputError("output folder exists and is not empty (use --overwrite)", dir);
  fs::create_directories(dir + "/clouds");
  const auto copy = fs::copy_options::overwrite_existing | fs::copy_options::recursive;
  // rig.yaml is written anew, not copied: its URDF and package paths may be relative to the
  // recording's folder and must resolve from the new one.
  io::writeRig(rec.rig(), dir + "/rig.yaml");
  for (const char* item : {"frames.csv", "robot", "groundtruth"})
    if (fs::exists(rec_dir + "/" + item)) fs::copy(rec_dir + "/" + item, dir + "/" + item, copy);
  const auto& cameras = rec.rig().cameras;
  perception::CloudFuser fuser(cameras, config.filter);
  std::vector<cv::Mat> depth(cameras.size());
  perception::FusedCloud fused;
  perception::PointCloud cloud;
  long written = 0, gaps = 0;
  if (args.per_camera)
    for (const auto& cam : cameras)
      if (cam.has_depth) fs::create_directories(dir + "/clouds/" + cam.name);
  for (std::size_t i = 0; i < rec.numFrames(); ++i) {
    const long frame = rec.frames()[i].frame;
    bool complete = true;
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      depth[c] = cv::Mat();
      if (!cameras[c].has_depth) continue;
      try {
        rec.depth(i, static_cast<int>(c), depth[c]);
      } catch (const std::exception& e) {
        std::cerr << "warning: " << e.what() << "\n";
        complete = false;
        ++gaps;
        continue;
      }
      if (args.per_camera) {
        fuser.projector(c)->toCameraCloud(depth[c], static_cast<std::uint8_t>(c), true, cloud);
        perception::writePcd(cloudPath(dir, cameras[c].name, frame), cloud, format);
        ++written;
      }
    }
    if (!args.per_camera && complete) {
      fuser.fuse(depth, fused);
      perception::writePcd(cloudPath(dir, "", frame), fused.cloud, format);
      ++written;
    }
  }
  std::cout << "wrote " << written << " PCD files for " << rec.numFrames() << " frames (" << gaps
            << " camera dropouts" << (args.per_camera ? "" : ": those frames have no file")
            << ") to " << dir << "\n";
  return 0;
}

int runConvert(const ConvertArgs& args) {
  if (!args.to_pcd.empty()) return runToPcd(args);
  if (args.out.empty()) throw InputError("bag conversion needs --out DIR", "", -1, "--out");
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
    "Convert RealSense bags (one per camera) to a recording, or a recording to PCD clouds",
    [](CLI::App& sub) {
      auto args = std::make_shared<ConvertArgs>();
      sub.add_option("inputs", args->bags,
                     "one .bag per rig camera, in rig order; or a recording folder (--to-pcd)")
          ->required()
          ->check(CLI::ExistingPath);
      sub.add_option("--out,-o", args->out, "recording folder to write (bag input)");
      sub.add_flag("--overwrite", args->overwrite, "write into an existing folder");
      sub.add_option("--to-pcd", args->to_pcd,
                     "write the recording as a PCD sequence folder (docs/formats.md)");
      sub.add_flag("--per-camera", args->per_camera,
                   "--to-pcd: one organised camera-frame cloud per camera instead of the fused "
                   "world-frame cloud");
      sub.add_option("--format", args->format,
                     "--to-pcd: binary_compressed (default), binary or ascii");
      sub.add_option("--config,-c", args->config,
                     "--to-pcd: monitor configuration whose crop box and voxel grid the fused "
                     "clouds get")
          ->check(CLI::ExistingFile);
      addBagOptions(sub, args->bag);
      return [args] { return runConvert(*args); };
    },
}};

}  // namespace
}  // namespace sepmon::app
