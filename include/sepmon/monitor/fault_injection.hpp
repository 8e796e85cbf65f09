#pragma once
// `--inject`: rehearse faults on any recording (docs/safety.md). A spec is a comma-separated
// list of kind[:camera]:probability, e.g. "dropout:cam_left:0.1,corrupt:0.01,nan:0.02".
// Kinds: dropout (depth image missing), stall (camera timestamp repeated), late (camera frame
// 0.1 s late), corrupt (depth image of the wrong type), openpose (malformed detections), nan
// (NaN in the joint states and a keypoint file), joints (joint states missing), order (frame
// number repeated). A camera-less kind hits every camera. Draws are seeded: the same seed
// injects the same faults. On a prepared cloud (PCD input) a dropout marks the camera missing
// from the frame's cloud, and corrupt removes the cloud as an unreadable file would.
#include <cstdint>
#include <string>
#include <vector>

#include "sepmon/io/rig.hpp"
#include "sepmon/monitor/frame_input.hpp"

namespace sepmon::monitor {

enum class FaultKind { kDropout, kStall, kLate, kCorrupt, kOpenPose, kNan, kJoints, kOrder };
const char* toString(FaultKind kind);

struct FaultSpec {
  FaultKind kind;
  int camera = -1;  // rig index, -1: all cameras (or not a camera fault)
  double probability = 0.0;
};

/// Parses a spec; throws sepmon::InputError naming '--inject' and the bad item.
std::vector<FaultSpec> parseFaultSpec(const std::string& text, const io::Rig& rig);

class FaultInjector {
 public:
  FaultInjector(const std::string& spec, const io::Rig& rig, std::uint64_t seed);
  bool enabled() const { return !faults_.empty(); }
  /// Applies the faults drawn for this frame. They are NOT announced in the frame: the monitor
  /// has to detect them itself; lastInjected() says what was done ("injected …").
  void apply(FrameInput& frame);
  const std::vector<std::string>& lastInjected() const { return injected_; }
  /// Frames in which a fault was injected so far.
  long injectedFrames() const { return injected_frames_; }

 private:
  std::vector<FaultSpec> faults_;
  std::vector<std::string> camera_names_;
  std::uint64_t seed_;
  std::vector<double> last_t_;
  long last_frame_ = -1;
  long injected_frames_ = 0;
  std::vector<std::string> injected_;
};

}  // namespace sepmon::monitor
