// RealSense SDK bag layout (librealsense src/media/ros/ros_file_format.h, ros_writer.cpp) and
// plain ROS depth topics.
#include "sepmon/io/realsense_bag.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <regex>
#include <stdexcept>

#include "sepmon/common/error.hpp"
#include "sepmon/io/ros_messages.hpp"

namespace sepmon::io {

namespace realsense {
std::string streamPrefix(int device, int sensor, int stream) {
  return "/device_" + std::to_string(device) + "/sensor_" + std::to_string(sensor) + "/Depth_" +
         std::to_string(stream);
}
std::string depthImageTopic(int device, int sensor, int stream) {
  return streamPrefix(device, sensor, stream) + "/image/data";
}
std::string cameraInfoTopic(int device, int sensor, int stream) {
  return streamPrefix(device, sensor, stream) + "/info/camera_info";
}
std::string streamInfoTopic(int device, int sensor, int stream) {
  return streamPrefix(device, sensor, stream) + "/info";
}
std::string depthUnitsTopic(int device, int sensor) {
  return "/device_" + std::to_string(device) + "/sensor_" + std::to_string(sensor) +
         "/option/Depth_Units/value";
}
}  // namespace realsense

BagTimeBase bagTimeBaseFromString(const std::string& name) {
  if (name == "header") return BagTimeBase::kHeader;
  if (name == "record") return BagTimeBase::kRecord;
  throw std::invalid_argument("unknown bag time base '" + name + "' (header, record)");
}

namespace {

bool isDepthEncoding(const std::string& e) { return e == "mono16" || e == "16UC1"; }

std::string topicList(const BagReader& reader) {
  std::string out;
  for (const std::string& t : reader.topics()) out += (out.empty() ? "" : ", ") + t;
  return out.empty() ? "(none)" : out;
}

}  // namespace

DepthBag::DepthBag(const std::string& path, const DepthBagOptions& options) : reader_(path) {
  if (!options.depth_topic.empty()) {
    depth_topic_ = options.depth_topic;
    const std::string type = reader_.topicType(depth_topic_);
    if (type.empty())
      throw InputError("no topic '" + depth_topic_ + "'; topics in the bag: " + topicList(reader_),
                       path, -1, "depth_topic");
    if (type != ros::kImage.name)
      throw InputError("topic '" + depth_topic_ + "' holds " + type + ", not " + ros::kImage.name,
                       path, -1, "depth_topic");
  } else {
    static const std::regex sdk(R"(^(/device_\d+/sensor_\d+/Depth_\d+)/image/data$)");
    std::smatch m;
    for (const std::string& t : reader_.topics())
      if (std::regex_match(t, m, sdk) && reader_.topicType(t) == ros::kImage.name) {
        depth_topic_ = t;
        prefix_ = m[1];
        sdk_ = true;
        break;
      }
    if (!sdk_)
      throw InputError(
          "no depth image topic: the bag has no RealSense SDK depth stream "
          "(/device_<d>/sensor_<s>/Depth_<i>/image/data) and no --depth-topic was given; "
          "topics in the bag: " +
              topicList(reader_),
          path, -1, "depth_topic");
  }
  if (sdk_) {
    // The prefix names the sensor: /device_<d>/sensor_<s>/Depth_<i>.
    info_topic_ = prefix_ + "/info/camera_info";
  } else if (!options.info_topic.empty()) {
    info_topic_ = options.info_topic;
    if (reader_.topicType(info_topic_) != ros::kCameraInfo.name)
      throw InputError("topic '" + info_topic_ + "' is not a " + ros::kCameraInfo.name +
                           " topic of the bag; topics: " + topicList(reader_),
                       path, -1, "info_topic");
  } else {
    const std::string sibling = depth_topic_.substr(0, depth_topic_.rfind('/')) + "/camera_info";
    if (reader_.topicType(sibling) == ros::kCameraInfo.name) info_topic_ = sibling;
  }
  if (!info_topic_.empty() && reader_.topicType(info_topic_).empty()) info_topic_.clear();
  context_ = path + ": " + depth_topic_;
  frames_ = reader_.messages(depth_topic_);
  if (frames_.empty())
    throw InputError("depth topic '" + depth_topic_ + "' has no messages", path, -1, "depth_topic");
  // Image size from the first frame; times from the chosen clock.
  ros::ImageInfo info;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  times_.resize(frames_.size());
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    if (i == 0 || options.time_base == BagTimeBase::kHeader) {
      const BagMessageView msg = reader_.read(frames_[i]);
      decodeImage(msg.data, msg.size, context_, info, data, size);
      if (i == 0) {
        intrinsics_.width = static_cast<int>(info.width);
        intrinsics_.height = static_cast<int>(info.height);
        if (info.depth_units > 0.0f) {
          depth_scale_ = info.depth_units;
          depth_scale_source_ = depth_topic_ + " depth_units";
        }
      }
    }
    times_[i] = options.time_base == BagTimeBase::kHeader ? info.header.stamp.seconds()
                                                          : frames_[i].time_ns * 1e-9;
  }
  // Frames in the order of the chosen clock (the record order may differ from the stamps).
  std::vector<std::size_t> order(frames_.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return times_[a] < times_[b]; });
  std::vector<BagMessageRef> frames(frames_.size());
  std::vector<double> times(frames_.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    frames[i] = frames_[order[i]];
    times[i] = times_[order[i]];
  }
  frames_.swap(frames);
  times_.swap(times);
  readCameraInfo();
  readDepthScale();
  if (sdk_) {
    const std::string stream_info = prefix_ + "/info";
    if (reader_.topicType(stream_info) == ros::kStreamInfo.name) {
      const auto refs = reader_.messages(stream_info);
      if (!refs.empty()) {
        const BagMessageView msg = reader_.read(refs.front());
        fps_ = ros::decodeStreamInfo(msg.data, msg.size, path + ": " + stream_info).fps;
      }
    }
  }
}

void DepthBag::readCameraInfo() {
  if (info_topic_.empty()) return;
  const auto refs = reader_.messages(info_topic_);
  if (refs.empty()) return;
  const BagMessageView msg = reader_.read(refs.front());
  const ros::CameraInfo info =
      ros::decodeCameraInfo(msg.data, msg.size, path() + ": " + info_topic_);
  if (static_cast<int>(info.width) != intrinsics_.width ||
      static_cast<int>(info.height) != intrinsics_.height)
    throw InputError("camera_info is " + std::to_string(info.width) + "x" +
                         std::to_string(info.height) + " but the depth images are " +
                         std::to_string(intrinsics_.width) + "x" +
                         std::to_string(intrinsics_.height),
                     path(), -1, info_topic_ + " width/height");
  if (!(info.K[0] > 0.0) || !(info.K[4] > 0.0))
    throw InputError("camera_info K has fx = " + std::to_string(info.K[0]) +
                         ", fy = " + std::to_string(info.K[4]) + " (must be > 0)",
                     path(), -1, info_topic_ + " K");
  intrinsics_.fx = info.K[0];
  intrinsics_.fy = info.K[4];
  intrinsics_.cx = info.K[2];
  intrinsics_.cy = info.K[5];
  has_camera_info_ = true;
  bool any = false;
  for (double d : info.D) any = any || d != 0.0;
  const std::string& model = info.distortion_model;
  const bool brown = model == "plumb_bob" || model == "Brown Conrady" || model.empty();
  if (any && brown && info.D.size() >= 5) {
    intrinsics_.k1 = info.D[0];
    intrinsics_.k2 = info.D[1];
    intrinsics_.p1 = info.D[2];
    intrinsics_.p2 = info.D[3];
    intrinsics_.k3 = info.D[4];
  } else if (any) {
    warnings_.push_back(path() + ": " + info_topic_ + ": distortion model '" + model + "' with " +
                        std::to_string(info.D.size()) +
                        " coefficients is not supported; the coefficients are ignored");
  }
}

void DepthBag::readDepthScale() {
  if (sdk_) {
    // /device_<d>/sensor_<s>/option/Depth_Units/value of the depth stream's sensor.
    const std::string topic = prefix_.substr(0, prefix_.rfind('/')) + "/option/Depth_Units/value";
    if (reader_.topicType(topic) == ros::kFloat32.name) {
      const auto refs = reader_.messages(topic);
      if (!refs.empty()) {
        const BagMessageView msg = reader_.read(refs.front());
        const float units = ros::decodeFloat32(msg.data, msg.size, path() + ": " + topic);
        if (!(units > 0.0f))
          throw InputError("depth units must be > 0, got " + std::to_string(units), path(), -1,
                           topic);
        depth_scale_ = units;
        depth_scale_source_ = topic;
        return;
      }
    }
  }
  if (depth_scale_ > 0.0) return;  // the SDK's per-image depth_units
  // REP 118: 16-bit depth images are in millimetres.
  depth_scale_ = 0.001;
  depth_scale_source_ = "16-bit depth in mm (REP 118)";
}

void DepthBag::readDepth(std::size_t i, cv::Mat& out) {
  if (i >= frames_.size()) throw std::out_of_range(context_ + ": frame index out of range");
  const BagMessageView msg = reader_.read(frames_[i]);
  ros::ImageInfo info;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  ros::decodeImage(msg.data, msg.size, context_, info, data, size);
  const long frame = static_cast<long>(i);
  if (!isDepthEncoding(info.encoding))
    throw InputError("encoding '" + info.encoding + "' is not 16-bit depth (mono16, 16UC1)",
                     context_, frame, "encoding");
  if (static_cast<int>(info.width) != intrinsics_.width ||
      static_cast<int>(info.height) != intrinsics_.height)
    throw InputError("image is " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                         ", the stream's first frame " + std::to_string(intrinsics_.width) + "x" +
                         std::to_string(intrinsics_.height),
                     context_, frame, "width/height");
  if (info.step < 2 * info.width)
    throw InputError("step " + std::to_string(info.step) + " is shorter than a row", context_,
                     frame, "step");
  out.create(intrinsics_.height, intrinsics_.width, CV_16UC1);
  for (int r = 0; r < intrinsics_.height; ++r) {
    const std::uint8_t* row = data + static_cast<std::size_t>(r) * info.step;
    auto* dst = out.ptr<std::uint16_t>(r);
    if (info.is_bigendian) {
      for (int c = 0; c < intrinsics_.width; ++c)
        dst[c] = static_cast<std::uint16_t>(row[2 * c] << 8 | row[2 * c + 1]);
    } else {
      std::memcpy(dst, row, 2 * static_cast<std::size_t>(intrinsics_.width));
    }
  }
}

RealSenseBagWriter::RealSenseBagWriter(const std::string& path, const perception::Camera& camera,
                                       double fps, BagCompression compression)
    : bag_(path, compression), camera_(camera) {
  // Static information at the SDK's static time (ros::TIME_MIN = 0 s + 1 ns).
  const std::uint64_t t_static = 1;
  auto put = [&](const std::string& topic, const ros::MessageType& type) {
    const std::uint32_t c = bag_.addConnection(topic, type.name, type.md5sum, type.definition);
    bag_.write(c, t_static, buffer_);
  };
  ros::encodeUInt32(realsense::kFileVersion, buffer_);
  put(realsense::kFileVersionTopic, ros::kUInt32);
  {
    const std::uint32_t c = bag_.addConnection("/device_0/info", ros::kKeyValue.name,
                                               ros::kKeyValue.md5sum, ros::kKeyValue.definition);
    ros::encodeKeyValue("Name", "Intel RealSense D435", buffer_);
    bag_.write(c, t_static, buffer_);
    ros::encodeKeyValue("Serial Number", camera.name, buffer_);
    bag_.write(c, t_static, buffer_);
  }
  ros::encodeKeyValue("Name", "Stereo Module", buffer_);
  put("/device_0/sensor_0/info", ros::kKeyValue);
  ros::encodeFloat32(static_cast<float>(camera.depth_scale), buffer_);
  put(realsense::depthUnitsTopic(0, 0), ros::kFloat32);
  ros::encodeString("Number of meters represented by a single depth unit", buffer_);
  put("/device_0/sensor_0/option/Depth_Units/description", ros::kString);
  ros::StreamInfo stream;
  stream.fps = static_cast<std::uint32_t>(std::lround(fps));
  stream.encoding = "mono16";
  stream.is_recommended = 1;
  ros::encodeStreamInfo(stream, buffer_);
  put(realsense::streamInfoTopic(), ros::kStreamInfo);
  ros::CameraInfo info;
  const perception::Intrinsics& in = camera.intrinsics;
  info.width = static_cast<std::uint32_t>(in.width);
  info.height = static_cast<std::uint32_t>(in.height);
  info.distortion_model = "Brown Conrady";
  info.D = {in.k1, in.k2, in.p1, in.p2, in.k3};
  info.K = {in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1};
  ros::encodeCameraInfo(info, buffer_);
  put(realsense::cameraInfoTopic(), ros::kCameraInfo);
  ros::encodeTransform({0, 0, 0}, {0, 0, 0, 1}, buffer_);
  put(realsense::streamPrefix(0, 0, 0) + "/tf/0", ros::kTransform);
  image_conn_ = bag_.addConnection(realsense::depthImageTopic(), ros::kImage.name,
                                   ros::kImage.md5sum, ros::kImage.definition);
  metadata_conn_ =
      bag_.addConnection(realsense::streamPrefix(0, 0, 0) + "/image/metadata", ros::kKeyValue.name,
                         ros::kKeyValue.md5sum, ros::kKeyValue.definition);
}

void RealSenseBagWriter::addDepth(double t_camera, std::uint32_t seq, const cv::Mat& depth,
                                  double t_record) {
  const perception::Intrinsics& in = camera_.intrinsics;
  if (depth.type() != CV_16UC1 || depth.cols != in.width || depth.rows != in.height)
    throw std::invalid_argument(camera_.name + ": depth must be CV_16UC1 of " +
                                std::to_string(in.width) + "x" + std::to_string(in.height));
  const cv::Mat packed = depth.isContinuous() ? depth : depth.clone();
  ros::ImageInfo info;
  info.header.seq = seq;
  info.header.stamp = ros::Time::fromSeconds(t_camera);
  info.width = static_cast<std::uint32_t>(in.width);
  info.height = static_cast<std::uint32_t>(in.height);
  info.encoding = "mono16";
  info.step = 2 * info.width;
  info.depth_units = static_cast<float>(camera_.depth_scale);
  ros::encodeImage(info, packed.data, packed.total() * 2, buffer_);
  const std::uint64_t t_ns =
      ros::Time::fromSeconds(t_record >= 0 ? t_record : t_camera).nanoseconds();
  bag_.write(image_conn_, t_ns, buffer_);
  ros::encodeKeyValue("timestamp_domain", "Hardware Clock", buffer_);
  bag_.write(metadata_conn_, t_ns, buffer_);
}

void RealSenseBagWriter::addJointState(double t, const std::vector<std::string>& names,
                                       const VecX& q, const std::string& topic) {
  if (joints_conn_ < 0)
    joints_conn_ = bag_.addConnection(topic, ros::kJointState.name, ros::kJointState.md5sum,
                                      ros::kJointState.definition);
  ros::JointState s;
  s.header.stamp = ros::Time::fromSeconds(t);
  s.name = names;
  s.position.assign(q.data(), q.data() + q.size());
  ros::encodeJointState(s, buffer_);
  bag_.write(static_cast<std::uint32_t>(joints_conn_), s.header.stamp.nanoseconds(), buffer_);
}

void writeRealSenseBag(const Recording& recording, int cam, const std::string& path,
                       BagCompression compression, bool joint_states) {
  const perception::Camera& camera = recording.rig().cameras.at(static_cast<std::size_t>(cam));
  RealSenseBagWriter writer(path, camera, recording.rig().fps, compression);
  cv::Mat depth;
  for (std::size_t i = 0; i < recording.numFrames(); ++i) {
    if (!std::filesystem::exists(recording.depthPath(i, cam))) continue;  // a dropped frame
    const FrameRecord& row = recording.frames()[i];
    const double t = row.t_camera.empty() ? row.t : row.t_camera[static_cast<std::size_t>(cam)];
    recording.depth(i, cam, depth);
    writer.addDepth(t, static_cast<std::uint32_t>(row.frame), depth);
  }
  if (joint_states) {
    const JointStates& js = recording.jointStates();
    for (std::size_t k = 0; k < js.size(); ++k)
      writer.addJointState(js.time(k), js.names(), js.sample(k));
  }
  writer.close();
}

}  // namespace sepmon::io
