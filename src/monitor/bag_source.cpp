// RealSense bags as the monitor's frame source.
#include "sepmon/monitor/bag_source.hpp"

#include <cmath>
#include <cstdio>

#include "sepmon/common/error.hpp"
#include "sepmon/io/ros_messages.hpp"

namespace sepmon::monitor {

namespace {

/// Bag and rig agree when they differ by no more than float32 rounding (the SDK stores
/// intrinsics and depth units as float): then the rig's value is kept exactly.
bool same(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b)); }

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

BagSource::BagSource(const std::vector<std::string>& bags, const io::Rig& rig,
                     const BagSourceOptions& options)
    : rig_(rig) {
  if (bags.size() != rig.cameras.size())
    throw InputError(std::to_string(bags.size()) + " bag(s) given for the " +
                         std::to_string(rig.cameras.size()) +
                         " cameras of the rig (one bag per camera, in rig order)",
                     "", -1, "bags");
  for (std::size_t c = 0; c < bags.size(); ++c) {
    bags_.push_back(std::make_unique<io::DepthBag>(bags[c], options.depth));
    for (const std::string& w : bags_.back()->warnings()) warnings_.push_back(w);
    compareWithRig(c, *bags_.back());
    times_.push_back(bags_.back()->times());
  }
  if (options.clock_offsets.empty()) {
    offsets_ = io::autoClockOffsets(times_);
  } else {
    if (options.clock_offsets.size() != bags.size())
      throw InputError(std::to_string(options.clock_offsets.size()) + " clock offsets given for " +
                           std::to_string(bags.size()) + " cameras",
                       "", -1, "clock_offsets");
    offsets_ = options.clock_offsets;
  }
  for (std::size_t c = 0; c < times_.size(); ++c)
    for (double& t : times_[c]) t += offsets_[c];
  const double period = 1.0 / rig_.fps;
  const double tolerance = options.tolerance_s < 0.0 ? 0.5 * period : options.tolerance_s;
  frames_ = io::alignCameraTimes(times_, period, tolerance);
  shift_ = options.zero_time ? frames_.front().t : 0.0;
  if (!options.joints_csv.empty()) joints_ = io::JointStates::readCsv(options.joints_csv);
  if (!options.joints_topic.empty()) readJointTopic(options);
}

BagSource::~BagSource() = default;

void BagSource::compareWithRig(std::size_t cam, const io::DepthBag& bag) {
  perception::Camera& camera = rig_.cameras[cam];
  perception::Intrinsics& rig_in = camera.intrinsics;
  const perception::Intrinsics& bag_in = bag.intrinsics();
  const std::string who = camera.name + " (" + bag.path() + ")";
  if (bag_in.width != rig_in.width || bag_in.height != rig_in.height)
    throw InputError("depth images are " + std::to_string(bag_in.width) + "x" +
                         std::to_string(bag_in.height) + " but rig camera '" + camera.name +
                         "' is " + std::to_string(rig_in.width) + "x" +
                         std::to_string(rig_in.height),
                     bag.path(), -1, bag.depthTopic() + " width/height");
  auto check = [&](const char* field, double& rig_value, double bag_value,
                   const std::string& source) {
    if (same(bag_value, rig_value)) return;
    warnings_.push_back(who + ": " + field + " differs: rig " + number(rig_value) + ", bag " +
                        number(bag_value) + " (" + source + "); the bag's value is used");
    rig_value = bag_value;
  };
  if (bag.hasCameraInfo()) {
    const std::string src = bag.infoTopic();
    check("fx", rig_in.fx, bag_in.fx, src);
    check("fy", rig_in.fy, bag_in.fy, src);
    check("cx", rig_in.cx, bag_in.cx, src);
    check("cy", rig_in.cy, bag_in.cy, src);
    check("k1", rig_in.k1, bag_in.k1, src);
    check("k2", rig_in.k2, bag_in.k2, src);
    check("p1", rig_in.p1, bag_in.p1, src);
    check("p2", rig_in.p2, bag_in.p2, src);
    check("k3", rig_in.k3, bag_in.k3, src);
  } else {
    warnings_.push_back(who + ": no camera_info in the bag; the rig's intrinsics are used");
  }
  check("depth_scale", camera.depth_scale, bag.depthScale(), bag.depthScaleSource());
  if (bag.fps() > 0.0 && !same(bag.fps(), rig_.fps))
    warnings_.push_back(who + ": stream fps " + number(bag.fps()) + " differs from the rig's " +
                        number(rig_.fps) + "; the rig's frame period sets the alignment");
}

void BagSource::readJointTopic(const BagSourceOptions& options) {
  std::unique_ptr<io::BagReader> own;
  io::BagReader* reader = nullptr;
  if (!options.joints_bag.empty()) {
    own = std::make_unique<io::BagReader>(options.joints_bag);
    reader = own.get();
  } else {
    for (auto& bag : bags_)
      if (!bag->reader().topicType(options.joints_topic).empty()) {
        reader = &bag->reader();
        break;
      }
    if (!reader)
      throw InputError("no camera bag has the joint-state topic", "", -1, options.joints_topic);
  }
  const std::string type = reader->topicType(options.joints_topic);
  if (type != io::ros::kJointState.name)
    throw InputError(type.empty() ? "no such topic in the bag" : "topic holds " + type,
                     reader->path(), -1, options.joints_topic);
  const std::string context = reader->path() + ": " + options.joints_topic;
  const auto refs = reader->messages(options.joints_topic);
  std::vector<io::ros::JointState> states;
  std::vector<double> times;
  for (const io::BagMessageRef& ref : refs) {
    const io::BagMessageView msg = reader->read(ref);
    states.push_back(io::ros::decodeJointState(msg.data, msg.size, context));
    times.push_back(options.depth.time_base == io::BagTimeBase::kHeader
                        ? states.back().header.stamp.seconds()
                        : ref.time_ns * 1e-9);
  }
  if (states.empty()) throw InputError("joint-state topic has no messages", context);
  std::vector<std::size_t> order(states.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return times[a] < times[b]; });
  joints_ = io::JointStates(states.front().name);
  VecX q(joints_.numJoints());
  for (std::size_t k : order) {
    const io::ros::JointState& s = states[k];
    if (s.name != joints_.names() || s.position.size() != s.name.size())
      throw InputError(
          "message " + std::to_string(k) + " names other joints or lacks positions than the first",
          context, -1, "name/position");
    // Joint states share the reference camera's clock (its offset and the timeline shift).
    const double t = times[k] + offsets_[0] - shift_;
    if (joints_.size() > 0 && t <= joints_.time(joints_.size() - 1)) continue;  // duplicate
    for (int j = 0; j < q.size(); ++j) q[j] = s.position[static_cast<std::size_t>(j)];
    joints_.add(t, q);
  }
}

void BagSource::read(std::size_t i, FrameInput& out) const {
  const io::AlignedFrame& f = frames_.at(i);
  out.frame = static_cast<long>(i);
  out.t = f.t - shift_;
  out.faults.clear();
  out.cameras.resize(rig_.cameras.size());
  for (std::size_t c = 0; c < rig_.cameras.size(); ++c) {
    CameraInput& cam = out.cameras[c];
    cam.openpose.reset();
    cam.openpose_fault.clear();
    cam.depth_ok = false;
    cam.depth_fault.clear();
    const long src = f.source[c];
    if (src < 0) {
      cam.t = -1.0;
      cam.depth_fault = rig_.cameras[c].name + ": dropout: no frame of " + bags_[c]->path() +
                        " within the alignment tolerance of t = " + number(out.t) + " s";
      continue;
    }
    cam.t = times_[c][static_cast<std::size_t>(src)] - shift_;
    try {
      bags_[c]->readDepth(static_cast<std::size_t>(src), cam.depth);
      cam.depth_ok = true;
    } catch (const std::exception& e) {
      cam.depth_fault = e.what();
    }
  }
  out.keypoints3d.reset();
  out.keypoints3d_fault.clear();
  out.q_ok = false;
  out.q_fault.clear();
  if (joints_.empty()) {
    out.q_fault = "no joint states (give --joints CSV or --joints-topic)";
    return;
  }
  try {
    joints_.at(out.t, out.q);
    out.q_ok = true;
  } catch (const std::exception& e) {
    out.q_fault = e.what();
  }
}

}  // namespace sepmon::monitor
