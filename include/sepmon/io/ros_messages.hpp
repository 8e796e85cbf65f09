#pragma once
// ROS 1 serialisation of the messages sepmon reads from and writes to bags: sensor_msgs/Image,
// sensor_msgs/CameraInfo, sensor_msgs/JointState, std_msgs/Float32, std_msgs/UInt32,
// std_msgs/String, diagnostic_msgs/KeyValue, geometry_msgs/Transform and the RealSense SDK's
// realsense_msgs/StreamInfo. Little-endian; strings and variable arrays carry a uint32 length;
// fixed arrays (CameraInfo K, R, P) do not. Decoders throw sepmon::InputError naming `context`
// (file and topic), the field and the byte position when a message is short.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sepmon::io::ros {

/// Type name, MD5 sum and message definition written into a bag's connection header.
struct MessageType {
  const char* name;
  const char* md5sum;
  const char* definition;
};
extern const MessageType kImage, kCameraInfo, kJointState, kFloat32, kUInt32, kString, kKeyValue,
    kTransform, kStreamInfo;

struct Time {
  std::uint32_t sec = 0, nsec = 0;
  double seconds() const { return sec + nsec * 1e-9; }
  std::uint64_t nanoseconds() const { return sec * 1000000000ull + nsec; }
  /// Nearest representable time; throws std::invalid_argument for t < 0 or t >= 2^32 s.
  static Time fromSeconds(double t);
  static Time fromNanoseconds(std::uint64_t ns);
};

struct Header {
  std::uint32_t seq = 0;
  Time stamp;
  std::string frame_id;
};

/// sensor_msgs/Image without its pixel data (decoding gives a pointer into the message).
struct ImageInfo {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string encoding;  // "mono16" (RealSense SDK) or "16UC1" for 16-bit depth
  std::uint8_t is_bigendian = 0;
  std::uint32_t step = 0;  // bytes per row
  // The RealSense SDK (header.version "1") appends a float32 depth unit after the data;
  // 0 when the message has none.
  float depth_units = 0.0f;
};
/// Decodes an Image; `data`/`data_size` point into `message`. Checks step * height == size.
void decodeImage(const std::uint8_t* message, std::size_t size, const std::string& context,
                 ImageInfo& info, const std::uint8_t*& data, std::size_t& data_size);
/// Encodes an Image (with the SDK's trailing depth_units when info.depth_units != 0).
void encodeImage(const ImageInfo& info, const std::uint8_t* data, std::size_t data_size,
                 std::vector<std::uint8_t>& out);

struct CameraInfo {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string distortion_model;  // "plumb_bob" (ROS), "Brown Conrady" (RealSense SDK), ...
  std::vector<double> D;
  std::array<double, 9> K{};   // row-major fx 0 cx; 0 fy cy; 0 0 1
  std::array<double, 9> R{};   // rectification rotation
  std::array<double, 12> P{};  // projection
  std::uint32_t binning_x = 0, binning_y = 0;
  std::uint32_t roi_x_offset = 0, roi_y_offset = 0, roi_height = 0, roi_width = 0;
  std::uint8_t roi_do_rectify = 0;
};
CameraInfo decodeCameraInfo(const std::uint8_t* message, std::size_t size,
                            const std::string& context);
void encodeCameraInfo(const CameraInfo& info, std::vector<std::uint8_t>& out);

struct JointState {
  Header header;
  std::vector<std::string> name;
  std::vector<double> position, velocity, effort;
};
JointState decodeJointState(const std::uint8_t* message, std::size_t size,
                            const std::string& context);
void encodeJointState(const JointState& state, std::vector<std::uint8_t>& out);

struct StreamInfo {
  std::uint32_t fps = 0;  // Hz
  std::string encoding;
  std::uint8_t is_recommended = 0;
};
StreamInfo decodeStreamInfo(const std::uint8_t* message, std::size_t size,
                            const std::string& context);
void encodeStreamInfo(const StreamInfo& info, std::vector<std::uint8_t>& out);

float decodeFloat32(const std::uint8_t* message, std::size_t size, const std::string& context);
void encodeFloat32(float value, std::vector<std::uint8_t>& out);
std::uint32_t decodeUInt32(const std::uint8_t* message, std::size_t size,
                           const std::string& context);
void encodeUInt32(std::uint32_t value, std::vector<std::uint8_t>& out);
void encodeString(const std::string& value, std::vector<std::uint8_t>& out);
void encodeKeyValue(const std::string& key, const std::string& value,
                    std::vector<std::uint8_t>& out);
/// geometry_msgs/Transform: translation (x, y, z) and rotation quaternion (x, y, z, w).
void encodeTransform(const std::array<double, 3>& translation,
                     const std::array<double, 4>& rotation_xyzw, std::vector<std::uint8_t>& out);

}  // namespace sepmon::io::ros
