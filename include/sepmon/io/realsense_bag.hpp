#pragma once
// One depth camera's stream in a ROS bag: the RealSense SDK's layout (librealsense
// src/media/ros/ros_file_format.h, file version 3) or plain sensor_msgs/Image + CameraInfo
// topics chosen by name (docs/formats.md, ## RealSense bag input). DepthBag reads it;
// RealSenseBagWriter writes the SDK's topics, types and headers.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sepmon/io/bag_reader.hpp"
#include "sepmon/io/bag_writer.hpp"
#include "sepmon/io/recording.hpp"
#include "sepmon/perception/camera.hpp"

namespace sepmon::io {

/// Topic names of the RealSense SDK's bag layout (device 0, sensor 0 = Stereo Module).
namespace realsense {
inline constexpr const char* kFileVersionTopic = "/file_version";
inline constexpr std::uint32_t kFileVersion = 3;  // get_file_version() of librealsense 2
std::string streamPrefix(int device, int sensor, int stream);  // "/device_0/sensor_0/Depth_0"
std::string depthImageTopic(int device = 0, int sensor = 0, int stream = 0);  // .../image/data
std::string cameraInfoTopic(int device = 0, int sensor = 0,
                            int stream = 0);  // .../info/camera_info
std::string streamInfoTopic(int device = 0, int sensor = 0, int stream = 0);  // .../info
std::string depthUnitsTopic(int device = 0, int sensor = 0);  // .../option/Depth_Units/value
}  // namespace realsense

/// Which clock a frame's time is read from.
enum class BagTimeBase {
  kHeader,  // the Image header.stamp (the SDK writes the camera's frame timestamp there)
  kRecord,  // the bag record time of the message
};
/// "header" | "record"; std::invalid_argument otherwise.
BagTimeBase bagTimeBaseFromString(const std::string& name);

struct DepthBagOptions {
  std::string depth_topic;  // "" = the SDK's /device_<d>/sensor_<s>/Depth_<i>/image/data
  std::string info_topic;   // "" = the SDK's camera_info, or <depth topic's folder>/camera_info
  BagTimeBase time_base = BagTimeBase::kHeader;
};

class DepthBag {
 public:
  /// Opens the bag and finds the depth stream, its intrinsics, depth unit and frame times.
  /// Throws sepmon::InputError naming the file and topic when there is no depth topic (the
  /// error lists the bag's topics), the topic is not a sensor_msgs/Image, or it has no frames.
  DepthBag(const std::string& path, const DepthBagOptions& options = {});

  const std::string& path() const { return reader_.path(); }
  const std::string& depthTopic() const { return depth_topic_; }
  const std::string& infoTopic() const { return info_topic_; }  // "" = none found
  bool sdkLayout() const { return sdk_; }
  /// Image size from the first frame; fx.. from CameraInfo when hasCameraInfo().
  const perception::Intrinsics& intrinsics() const { return intrinsics_; }
  bool hasCameraInfo() const { return has_camera_info_; }
  double depthScale() const { return depth_scale_; }  // m per unit
  const std::string& depthScaleSource() const { return depth_scale_source_; }
  double fps() const { return fps_; }  // Hz from the SDK's StreamInfo, 0 = unknown
  /// Things the reader noticed but could not use (unsupported distortion model, ...).
  const std::vector<std::string>& warnings() const { return warnings_; }

  std::size_t size() const { return frames_.size(); }
  /// Frame times (s, the chosen time base), non-decreasing.
  const std::vector<double>& times() const { return times_; }
  /// Depth of frame i as CV_16UC1 (reusing `out`). Throws sepmon::InputError naming the file,
  /// topic, frame i and field on a bad encoding, size or byte order.
  void readDepth(std::size_t i, cv::Mat& out);
  BagReader& reader() { return reader_; }

 private:
  void readCameraInfo();
  void readDepthScale();
  BagReader reader_;
  std::string depth_topic_, info_topic_, prefix_;
  bool sdk_ = false;
  perception::Intrinsics intrinsics_;
  bool has_camera_info_ = false;
  double depth_scale_ = 0.0;
  std::string depth_scale_source_;
  double fps_ = 0.0;
  std::vector<std::string> warnings_;
  std::vector<BagMessageRef> frames_;
  std::vector<double> times_;
  std::string context_;  // "file: topic" for message errors
};

/// Writes one camera's depth stream with the RealSense SDK's topics, types and headers:
/// /file_version, /device_0/info, /device_0/sensor_0/info, the Depth_Units option,
/// .../Depth_0/info (StreamInfo), .../Depth_0/info/camera_info, .../Depth_0/tf/0 and one
/// .../Depth_0/image/data Image (mono16, with the SDK's trailing depth_units) per frame, plus
/// its .../image/metadata. Optionally sensor_msgs/JointState on a topic of choice.
class RealSenseBagWriter {
 public:
  RealSenseBagWriter(const std::string& path, const perception::Camera& camera, double fps,
                     BagCompression compression = BagCompression::kNone);
  /// One frame: header.stamp = t_camera (s), bag record time = t_record (s; < 0: t_camera),
  /// header.seq = seq. depth must be CV_16UC1 of the camera's size.
  void addDepth(double t_camera, std::uint32_t seq, const cv::Mat& depth, double t_record = -1);
  void addJointState(double t, const std::vector<std::string>& names, const VecX& q,
                     const std::string& topic = "/joint_states");
  void close() { bag_.close(); }

 private:
  BagWriter bag_;
  perception::Camera camera_;
  std::uint32_t image_conn_ = 0, metadata_conn_ = 0;
  long joints_conn_ = -1;
  std::vector<std::uint8_t> buffer_;
};

/// Writes camera `cam` of a recording as a RealSense bag: every frame whose depth PNG exists
/// (header.stamp and record time = the frame's t_<cam>, or t), seq = frame number; with
/// `joint_states`, the recording's joint samples on /joint_states.
void writeRealSenseBag(const Recording& recording, int cam, const std::string& path,
                       BagCompression compression = BagCompression::kNone,
                       bool joint_states = false);

}  // namespace sepmon::io
