// ROS 1 message (de)serialisation for bag input (field order of the .msg definitions).
#include "sepmon/io/ros_messages.hpp"

#include <cmath>
#include <stdexcept>

#include "bag_bytes.hpp"
#include "sepmon/common/error.hpp"

namespace sepmon::io::ros {

using detail::RosBuffer;
using detail::RosCursor;

namespace {
// Dependency block appended to definitions that use std_msgs/Header (gendeps layout).
#define SEPMON_HEADER_DEF                                                                \
  "\n================================================================================\n" \
  "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n"
}  // namespace

const MessageType kImage{"sensor_msgs/Image", "060021388200f6f0f447d0fcd9c64743",
                         "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
                         "uint8 is_bigendian\nuint32 step\nuint8[] data\n" SEPMON_HEADER_DEF};
const MessageType kCameraInfo{
    "sensor_msgs/CameraInfo", "c9a58c1b0b154e0e6da7578cb991d214",
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] D\n"
    "float64[9] K\nfloat64[9] R\nfloat64[12] P\nuint32 binning_x\nuint32 binning_y\n"
    "RegionOfInterest roi\n" SEPMON_HEADER_DEF
    "================================================================================\n"
    "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\n"
    "uint32 width\nbool do_rectify\n"};
const MessageType kJointState{"sensor_msgs/JointState", "3066dcd76a6cfaef579bd0f34173e9fd",
                              "std_msgs/Header header\nstring[] name\nfloat64[] position\n"
                              "float64[] velocity\nfloat64[] effort\n" SEPMON_HEADER_DEF};
const MessageType kFloat32{"std_msgs/Float32", "73fcbf46b49191e672908e50842a83d4",
                           "float32 data\n"};
const MessageType kUInt32{"std_msgs/UInt32", "304a39449588c7f8ce2df6e8001c5fce", "uint32 data\n"};
const MessageType kString{"std_msgs/String", "992ce8a1687cec8c8bd883ec73ca41d1", "string data\n"};
const MessageType kKeyValue{"diagnostic_msgs/KeyValue", "cf57fdc6617a881a88c16e768132149c",
                            "string key\nstring value\n"};
const MessageType kTransform{
    "geometry_msgs/Transform", "ac9eff44abf714214112b05d54a3cf9b",
    "Vector3 translation\nQuaternion rotation\n"
    "================================================================================\n"
    "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
    "================================================================================\n"
    "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"};
const MessageType kStreamInfo{"realsense_msgs/StreamInfo", "311d7e24eac31bb87271d041bf70ff7d",
                              "uint32 fps\nstring encoding\nbool is_recommended\n"};

Time Time::fromSeconds(double t) {
  if (!(t >= 0.0) || t >= 4294967296.0)
    throw std::invalid_argument("ROS time must lie in [0, 2^32) s, got " + std::to_string(t));
  return fromNanoseconds(static_cast<std::uint64_t>(std::llround(t * 1e9)));
}

Time Time::fromNanoseconds(std::uint64_t ns) {
  Time out;
  out.sec = static_cast<std::uint32_t>(ns / 1000000000ull);
  out.nsec = static_cast<std::uint32_t>(ns % 1000000000ull);
  return out;
}

namespace {

void readHeader(RosCursor& c, Header& h) {
  h.seq = c.u32("header.seq");
  h.stamp.sec = c.u32("header.stamp");
  h.stamp.nsec = c.u32("header.stamp");
  c.string(h.frame_id, "header.frame_id");
}
void writeHeader(RosBuffer& b, const Header& h) {
  b.u32(h.seq);
  b.u32(h.stamp.sec);
  b.u32(h.stamp.nsec);
  b.string(h.frame_id);
}
void readDoubles(RosCursor& c, std::vector<double>& out, const char* field) {
  out.resize(c.count(8, field));
  for (double& v : out) v = c.f64(field);
}
void writeDoubles(RosBuffer& b, const std::vector<double>& v) {
  b.u32(static_cast<std::uint32_t>(v.size()));
  for (double x : v) b.f64(x);
}
void expectEnd(const RosCursor& c, const char* type) {
  if (c.remaining() != 0)
    throw InputError(
        std::string(type) + " has " + std::to_string(c.remaining()) + " bytes after its last field",
        c.context(), -1, "size");
}

}  // namespace

void decodeImage(const std::uint8_t* message, std::size_t size, const std::string& context,
                 ImageInfo& info, const std::uint8_t*& data, std::size_t& data_size) {
  RosCursor c(message, size, context);
  readHeader(c, info.header);
  info.height = c.u32("height");
  info.width = c.u32("width");
  c.string(info.encoding, "encoding");
  info.is_bigendian = c.u8("is_bigendian");
  info.step = c.u32("step");
  data_size = c.count(1, "data");
  data = c.take(data_size, "data");
  if (static_cast<std::uint64_t>(info.step) * info.height != data_size)
    throw InputError("data holds " + std::to_string(data_size) + " bytes, step " +
                         std::to_string(info.step) + " x height " + std::to_string(info.height) +
                         " needs " +
                         std::to_string(static_cast<std::uint64_t>(info.step) * info.height),
                     context, -1, "data");
  info.depth_units = c.remaining() == 4 ? c.f32("depth_units") : 0.0f;
  expectEnd(c, "sensor_msgs/Image");
}

void encodeImage(const ImageInfo& info, const std::uint8_t* data, std::size_t data_size,
                 std::vector<std::uint8_t>& out) {
  out.clear();
  RosBuffer b(out);
  writeHeader(b, info.header);
  b.u32(info.height);
  b.u32(info.width);
  b.string(info.encoding);
  b.u8(info.is_bigendian);
  b.u32(info.step);
  b.u32(static_cast<std::uint32_t>(data_size));
  b.bytes(data, data_size);
  if (info.depth_units != 0.0f) b.f32(info.depth_units);
}

CameraInfo decodeCameraInfo(const std::uint8_t* message, std::size_t size,
                            const std::string& context) {
  RosCursor c(message, size, context);
  CameraInfo info;
  readHeader(c, info.header);
  info.height = c.u32("height");
  info.width = c.u32("width");
  c.string(info.distortion_model, "distortion_model");
  readDoubles(c, info.D, "D");
  for (double& v : info.K) v = c.f64("K");
  for (double& v : info.R) v = c.f64("R");
  for (double& v : info.P) v = c.f64("P");
  info.binning_x = c.u32("binning_x");
  info.binning_y = c.u32("binning_y");
  info.roi_x_offset = c.u32("roi.x_offset");
  info.roi_y_offset = c.u32("roi.y_offset");
  info.roi_height = c.u32("roi.height");
  info.roi_width = c.u32("roi.width");
  info.roi_do_rectify = c.u8("roi.do_rectify");
  expectEnd(c, "sensor_msgs/CameraInfo");
  return info;
}

void encodeCameraInfo(const CameraInfo& info, std::vector<std::uint8_t>& out) {
  out.clear();
  RosBuffer b(out);
  writeHeader(b, info.header);
  b.u32(info.height);
  b.u32(info.width);
  b.string(info.distortion_model);
  writeDoubles(b, info.D);
  for (double v : info.K) b.f64(v);
  for (double v : info.R) b.f64(v);
  for (double v : info.P) b.f64(v);
  b.u32(info.binning_x);
  b.u32(info.binning_y);
  b.u32(info.roi_x_offset);
  b.u32(info.roi_y_offset);
  b.u32(info.roi_height);
  b.u32(info.roi_width);
  b.u8(info.roi_do_rectify);
}

JointState decodeJointState(const std::uint8_t* message, std::size_t size,
                            const std::string& context) {
  RosCursor c(message, size, context);
  JointState s;
  readHeader(c, s.header);
  s.name.resize(c.count(4, "name"));
  for (std::string& n : s.name) c.string(n, "name");
  readDoubles(c, s.position, "position");
  readDoubles(c, s.velocity, "velocity");
  readDoubles(c, s.effort, "effort");
  expectEnd(c, "sensor_msgs/JointState");
  return s;
}

void encodeJointState(const JointState& state, std::vector<std::uint8_t>& out) {
  out.clear();
  RosBuffer b(out);
  writeHeader(b, state.header);
  b.u32(static_cast<std::uint32_t>(state.name.size()));
  for (const std::string& n : state.name) b.string(n);
  writeDoubles(b, state.position);
  writeDoubles(b, state.velocity);
  writeDoubles(b, state.effort);
}

StreamInfo decodeStreamInfo(const std::uint8_t* message, std::size_t size,
                            const std::string& context) {
  RosCursor c(message, size, context);
  StreamInfo s;
  s.fps = c.u32("fps");
  c.string(s.encoding, "encoding");
  s.is_recommended = c.u8("is_recommended");
  expectEnd(c, "realsense_msgs/StreamInfo");
  return s;
}

void encodeStreamInfo(const StreamInfo& info, std::vector<std::uint8_t>& out) {
  out.clear();
  RosBuffer b(out);
  b.u32(info.fps);
  b.string(info.encoding);
  b.u8(info.is_recommended);
}

float decodeFloat32(const std::uint8_t* message, std::size_t size, const std::string& context) {
  RosCursor c(message, size, context);
  const float v = c.f32("data");
  expectEnd(c, "std_msgs/Float32");
  return v;
}
void encodeFloat32(float value, std::vector<std::uint8_t>& out) {
  out.clear();
  RosBuffer(out).f32(value);
}
std::uint32_t decodeUInt32(const std::uint8_t* message, std::size_t size,
                           const std::string& context) {
  RosCursor c(message, size, context);
  const std::uint32_t v = c.u32("data");
  expectEnd(c, "std_msgs/UInt32");
  return v;
}
void encodeUInt32(std::uint32_t value, std::vector<std::uint8_t>& out) {
  out.clear();
  RosBuffer(out).u32(value);
}
void encodeString(const std::string& value, std::vector<std::uint8_t>& out) {
  out.clear();
  RosBuffer(out).string(value);
}
void encodeKeyValue(const std::string& key, const std::string& value,
                    std::vector<std::uint8_t>& out) {
  out.clear();
  RosBuffer b(out);
  b.string(key);
  b.string(value);
}
void encodeTransform(const std::array<double, 3>& translation,
                     const std::array<double, 4>& rotation_xyzw, std::vector<std::uint8_t>& out) {
  out.clear();
  RosBuffer b(out);
  for (double v : translation) b.f64(v);
  for (double v : rotation_xyzw) b.f64(v);
}

}  // namespace sepmon::io::ros
