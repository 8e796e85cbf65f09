#pragma once
// A recording folder (docs/formats.md, ## Recording):
//   rig.yaml
//   frames.csv                                          frame,t[,t_<cam>...]
//   cameras/<cam>/depth/<frame:06d>.png                 16-bit depth, unit depth_scale, 0 = none
//   cameras/<cam>/openpose/<frame:06d>_keypoints.json   optional OpenPose 2D (--write_json)
//   keypoints3d/<frame:06d>_keypoints.json              optional OpenPose 3D (world frame)
//   robot/joint_states.csv                              t,<joint names...>
//   groundtruth/                                        simulator only (groundtruth.hpp)
// One reader (Recording) and one writer (RecordingWriter), used by the simulator, the monitor
// and the tests alike.
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sepmon/io/groundtruth.hpp"
#include "sepmon/io/joint_states.hpp"
#include "sepmon/io/openpose_writer.hpp"
#include "sepmon/io/rig.hpp"

namespace sepmon::io {

/// One row of frames.csv.
struct FrameRecord {
  long frame = 0;                // frame number (names the per-frame files)
  double t = 0.0;                // s, the frame's time (joint states are read at it)
  std::vector<double> t_camera;  // s, per rig camera (rig order); empty when not recorded
  bool operator==(const FrameRecord& o) const {
    return frame == o.frame && t == o.t && t_camera == o.t_camera;
  }
};

/// Paths of the per-frame files inside a recording folder.
std::string depthImagePath(const std::string& dir, const std::string& camera, long frame);
std::string openPosePath(const std::string& dir, const std::string& camera, long frame);
std::string keypoints3dPath(const std::string& dir, long frame);

/// Read access to a recording. Opening reads rig.yaml, frames.csv, robot/joint_states.csv and
/// groundtruth/ (when present); per-frame images are read on demand. Frame accessors take the
/// row index i of frames.csv (0 <= i < numFrames()); frames()[i].frame is the file number.
class Recording {
 public:
  /// Throws sepmon::InputError naming the file and field when rig.yaml, frames.csv or
  /// joint_states.csv is missing or malformed, or when the joint states do not cover the
  /// frame times.
  static Recording open(const std::string& dir);

  const std::string& dir() const { return dir_; }
  const Rig& rig() const { return rig_; }
  const std::vector<FrameRecord>& frames() const { return frames_; }
  std::size_t numFrames() const { return frames_.size(); }
  /// Row index of frame number `frame`, -1 when absent.
  long indexOf(long frame) const;

  /// Depth image of camera `cam` (rig index) at row i: CV_16UC1 of the camera's size.
  /// Throws sepmon::InputError naming the file and frame when it is missing, not 16-bit or of
  /// the wrong size; std::out_of_range for a bad i or cam.
  cv::Mat depth(std::size_t i, int cam) const;
  void depth(std::size_t i, int cam, cv::Mat& out) const;
  std::string depthPath(std::size_t i, int cam) const;
  /// The OpenPose 2D JSON of camera `cam` at row i, when the file exists.
  std::optional<std::string> openPosePath(std::size_t i, int cam) const;
  /// The OpenPose 3D JSON at row i, when the file exists.
  std::optional<std::string> keypoints3dPath(std::size_t i) const;

  const JointStates& jointStates() const { return joints_; }
  /// Joint values at frames()[i].t (joint_states.csv order), interpolated between samples.
  /// Throws sepmon::InputError naming the file and frame when the samples around that time are
  /// more than kMaxJointGap median sample intervals apart (joint states missing for the frame:
  /// an interpolation across the gap would be a guess, not a measurement).
  void jointState(std::size_t i, VecX& q) const;
  static constexpr double kMaxJointGap = 2.0;
  VecX jointState(std::size_t i) const;

  bool hasGroundTruth() const { return groundtruth_ != nullptr; }
  /// Throws std::logic_error when the recording has no ground truth.
  const GroundTruth& groundTruth() const;
  /// Ground truth of row i, nullptr when absent.
  const GroundTruthFrame* groundTruth(std::size_t i) const;

 private:
  void checkIndex(std::size_t i, int cam) const;
  std::string dir_;
  Rig rig_;
  std::vector<FrameRecord> frames_;
  JointStates joints_;
  double max_joint_gap_ = 0.0;  // s; 0: no limit (fewer than two samples)
  std::shared_ptr<const GroundTruth> groundtruth_;
  std::vector<long> gt_index_;  // row -> index into groundtruth_->frames, -1 when absent
};

/// Writes a recording folder in the layout above. Per-frame data can come in any order; each
/// CSV is flushed after each row, so an interrupted run keeps what it wrote.
class RecordingWriter {
 public:
  /// Creates `dir` (which must not exist or be empty unless `overwrite`) and writes rig.yaml.
  /// `joint_names` are the joint_states.csv columns (the robot's q order).
  RecordingWriter(const std::string& dir, const Rig& rig,
                  const std::vector<std::string>& joint_names, bool overwrite = false);
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  const std::string& dir() const { return dir_; }
  const Rig& rig() const { return rig_; }

  /// Appends a row to frames.csv (t_camera empty or one per camera; frame numbers increasing).
  void addFrame(const FrameRecord& record);
  void writeDepth(long frame, int cam, const cv::Mat& depth);
  void writeOpenPose(long frame, int cam, const std::vector<OpenPosePerson>& people);
  void writeKeypoints3d(long frame, const std::vector<OpenPosePerson>& people);
  /// Appends a sample to robot/joint_states.csv (times strictly increasing).
  void addJointState(double t, const VecX& q);
  /// Starts groundtruth/ (once) and appends frames to it.
  void beginGroundTruth(const GroundTruthInfo& info);
  void addGroundTruth(const GroundTruthFrame& frame);

 private:
  void writeFramesHeader(bool with_cameras);
  std::string dir_;
  Rig rig_;
  std::vector<std::string> joint_names_;
  std::unique_ptr<std::ofstream> frames_csv_;
  std::unique_ptr<std::ofstream> joints_csv_;
  std::unique_ptr<GroundTruthWriter> groundtruth_;
  long last_frame_ = -1;
  bool frames_with_cameras_ = false;
  bool first_frame_ = true;
  double last_joint_t_ = 0.0;
  bool have_joint_ = false;
};

}  // namespace sepmon::io
