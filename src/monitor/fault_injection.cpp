#include "sepmon/monitor/fault_injection.hpp"

#include <limits>
#include <memory>
#include <sstream>
#include <utility>

#include "sepmon/common/error.hpp"
#include "sepmon/uncertainty/random_stream.hpp"

namespace sepmon::monitor {
namespace {

constexpr FaultKind kKinds[] = {FaultKind::kDropout, FaultKind::kStall,    FaultKind::kLate,
                                FaultKind::kCorrupt, FaultKind::kOpenPose, FaultKind::kNan,
                                FaultKind::kJoints,  FaultKind::kOrder};

bool isCameraFault(FaultKind k) {
  return k == FaultKind::kDropout || k == FaultKind::kStall || k == FaultKind::kLate ||
         k == FaultKind::kCorrupt || k == FaultKind::kOpenPose;
}

}  // namespace

const char* toString(FaultKind kind) {
  switch (kind) {
    case FaultKind::kDropout:
      return "dropout";
    case FaultKind::kStall:
      return "stall";
    case FaultKind::kLate:
      return "late";
    case FaultKind::kCorrupt:
      return "corrupt";
    case FaultKind::kOpenPose:
      return "openpose";
    case FaultKind::kNan:
      return "nan";
    case FaultKind::kJoints:
      return "joints";
    case FaultKind::kOrder:
      return "order";
  }
  return "?";
}

std::vector<FaultSpec> parseFaultSpec(const std::string& text, const io::Rig& rig) {
  std::vector<FaultSpec> out;
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    if (item.empty()) continue;
    std::vector<std::string> parts;
    std::stringstream ss(item);
    for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
    const auto fail = [&](const std::string& why) {
      throw InputError("'" + item + "': " + why, "", -1, "--inject");
    };
    if (parts.size() < 2 || parts.size() > 3) fail("expected kind[:camera]:probability");
    FaultSpec spec{FaultKind::kDropout, -1, 0.0};
    bool known = false;
    for (FaultKind k : kKinds)
      if (parts[0] == toString(k)) spec.kind = k, known = true;
    if (!known)
      fail("unknown fault kind (dropout, stall, late, corrupt, openpose, nan, joints, order)");
    if (parts.size() == 3) {
      if (!isCameraFault(spec.kind)) fail("this fault kind takes no camera");
      try {
        spec.camera = rig.cameraIndex(parts[1]);
      } catch (const std::invalid_argument&) {
        fail("no camera '" + parts[1] + "' in the rig");
      }
    }
    try {
      std::size_t used = 0;
      spec.probability = std::stod(parts.back(), &used);
      if (used != parts.back().size()) throw std::invalid_argument("trailing characters");
    } catch (const std::exception&) {
      fail("probability is not a number");
    }
    if (!(spec.probability >= 0.0 && spec.probability <= 1.0)) fail("probability outside [0, 1]");
    out.push_back(spec);
  }
  return out;
}

FaultInjector::FaultInjector(const std::string& spec, const io::Rig& rig, std::uint64_t seed)
    : faults_(parseFaultSpec(spec, rig)), seed_(seed ^ 0x5eb0f417ULL) {
  for (const auto& c : rig.cameras) camera_names_.push_back(c.name);
  last_t_.assign(rig.cameras.size(), -1.0);
}

void FaultInjector::apply(FrameInput& frame) {
  injected_.clear();
  if (faults_.empty()) return;
  uncertainty::RandomStream rng(seed_, 0, static_cast<std::uint64_t>(std::max(0L, frame.frame)));
  injected_.clear();
  const auto note = [&](const std::string& what) { injected_.push_back("injected " + what); };
  for (const FaultSpec& f : faults_) {
    if (isCameraFault(f.kind)) {
      for (std::size_t c = 0; c < frame.cameras.size(); ++c) {
        if (f.camera >= 0 && static_cast<std::size_t>(f.camera) != c) continue;
        if (rng.uniform() >= f.probability) continue;
        CameraInput& cam = frame.cameras[c];
        const std::string& name = camera_names_[c];
        switch (f.kind) {
          case FaultKind::kDropout:
            cam.depth = cv::Mat();
            cam.depth_ok = false;
            cam.depth_fault = "injected dropout";
            cam.openpose.reset();
            if (frame.cloud && c < frame.cloud->status.size()) {
              // A prepared cloud (PCD input): the camera reports its part missing. A copy, so
              // that the source's buffer stays as read.
              auto copy = std::make_shared<perception::FusedCloud>(*frame.cloud);
              copy->status[c] = perception::CameraFrameStatus::kMissing;
              frame.cloud = std::move(copy);
            }
            note("dropout of " + name);
            break;
          case FaultKind::kStall:
            if (last_t_[c] >= 0.0) cam.t = last_t_[c], note("stall of " + name);
            break;
          case FaultKind::kLate:
            cam.t += 0.1;
            note("late frame of " + name);
            break;
          case FaultKind::kCorrupt:
            if (frame.cloud) {  // a PCD file that cannot be read: the frame has no cloud
              frame.cloud.reset();
              frame.cloud_fault = "cloud: injected corrupt PCD file";
              note("corrupt cloud");
            } else if (cam.depth_ok) {
              cv::Mat bytes;
              cam.depth.convertTo(bytes, CV_8U, 1.0 / 256.0);
              cam.depth = bytes;  // what a PNG decoded as 8-bit looks like
              note("corrupt depth image of " + name);
            }
            break;
          case FaultKind::kOpenPose:
            cam.openpose.reset();
            cam.openpose_fault = name + ": injected malformed OpenPose file";
            note("malformed OpenPose of " + name);
            break;
          default:
            break;
        }
      }
    } else if (rng.uniform() < f.probability) {
      switch (f.kind) {
        case FaultKind::kNan:
          if (frame.q.size() > 0) frame.q[0] = std::numeric_limits<double>::quiet_NaN();
          note("NaN joint state");
          break;
        case FaultKind::kJoints:
          frame.q_ok = false;
          frame.q_fault = "injected missing joint state";
          note("missing joint state");
          break;
        case FaultKind::kOrder:
          if (last_frame_ >= 0) frame.frame = last_frame_, note("repeated frame number");
          break;
        default:
          break;
      }
    }
  }
  for (std::size_t c = 0; c < frame.cameras.size(); ++c) last_t_[c] = frame.cameras[c].t;
  last_frame_ = frame.frame;
  if (!injected_.empty()) ++injected_frames_;
}

}  // namespace sepmon::monitor
