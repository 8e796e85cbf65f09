// Recording folder reader and writer.
#include "sepmon/io/recording.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "sepmon/common/error.hpp"
#include "sepmon/io/depth_png.hpp"
#include "text_format.hpp"

namespace fs = std::filesystem;

namespace sepmon::io {
namespace {

std::string frameName(long frame, const char* suffix) {
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), "%06ld%s", frame, suffix);
  return buffer;
}

std::vector<FrameRecord> readFrames(const std::string& path, const Rig& rig) {
  const auto table = detail::CsvTable::read(path);
  if (table.header.size() < 2 || table.header[0] != "frame" || table.header[1] != "t")
    throw InputError("header must start with frame,t", path, -1, "header");
  // Optional t_<cam> columns, each naming a rig camera; all or none.
  std::vector<int> camera_column(rig.cameras.size(), -1);
  for (std::size_t c = 2; c < table.header.size(); ++c) {
    const std::string& name = table.header[c];
    if (name.rfind("t_", 0) != 0)
      throw InputError("unknown column (expected t_<camera>)", path, -1, name);
    int cam = -1;
    try {
      cam = rig.cameraIndex(name.substr(2));
    } catch (const std::invalid_argument&) {
      throw InputError("column names a camera that rig.yaml does not have", path, -1, name);
    }
    if (camera_column[static_cast<std::size_t>(cam)] >= 0)
      throw InputError("duplicate column", path, -1, name);
    camera_column[static_cast<std::size_t>(cam)] = static_cast<int>(c);
  }
  const bool per_camera = table.header.size() > 2;
  if (per_camera && table.header.size() != 2 + rig.cameras.size())
    throw InputError("give a t_<camera> column for every camera of rig.yaml or none", path, -1,
                     "header");
  std::vector<FrameRecord> frames;
  frames.reserve(table.rows.size());
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    FrameRecord f;
    f.frame = table.integer(r, 0);
    f.t = table.number(r, 1);
    if (f.frame < 0) throw InputError("negative frame number", path, f.frame, table.where(r, 0));
    if (!std::isfinite(f.t)) throw InputError("non-finite time", path, f.frame, table.where(r, 1));
    if (!frames.empty() && f.frame <= frames.back().frame)
      throw InputError("frame numbers must increase", path, f.frame, table.where(r, 0));
    if (!frames.empty() && f.t < frames.back().t)
      throw InputError("frame times must not decrease", path, f.frame, table.where(r, 1));
    if (per_camera)
      for (int col : camera_column) {
        f.t_camera.push_back(table.number(r, col));
        if (!std::isfinite(f.t_camera.back()))
          throw InputError("non-finite time", path, f.frame, table.where(r, col));
      }
    frames.push_back(std::move(f));
  }
  return frames;
}

}  // namespace

std::string depthImagePath(const std::string& dir, const std::string& camera, long frame) {
  return dir + "/cameras/" + camera + "/depth/" + frameName(frame, ".png");
}

std::string openPosePath(const std::string& dir, const std::string& camera, long frame) {
  return dir + "/cameras/" + camera + "/openpose/" + frameName(frame, "_keypoints.json");
}

std::string keypoints3dPath(const std::string& dir, long frame) {
  return dir + "/keypoints3d/" + frameName(frame, "_keypoints.json");
}

// ---------------------------------------------------------------- reader

Recording Recording::open(const std::string& dir) {
  if (!fs::is_directory(dir)) throw InputError("not a recording folder", dir);
  Recording rec;
  rec.dir_ = dir;
  rec.rig_ = readRig(dir + "/rig.yaml");
  rec.frames_ = readFrames(dir + "/frames.csv", rec.rig_);
  const std::string joints = dir + "/robot/joint_states.csv";
  rec.joints_ = JointStates::readCsv(joints);
  rec.max_joint_gap_ = kMaxJointGap * rec.joints_.medianInterval();
  if (!rec.frames_.empty()) {
    if (rec.joints_.empty()) throw InputError("no joint samples for the frames", joints);
    const double t0 = rec.joints_.time(0), t1 = rec.joints_.time(rec.joints_.size() - 1);
    for (const auto& f : rec.frames_)
      if (f.t < t0 - 1e-9 || f.t > t1 + 1e-9)
        throw InputError("frame time " + detail::formatDouble(f.t) +
                             " s is outside the joint samples [" + detail::formatDouble(t0) + ", " +
                             detail::formatDouble(t1) + "] s",
                         joints, f.frame);
  }
  if (fs::is_directory(dir + "/groundtruth")) {
    auto gt = std::make_shared<GroundTruth>(GroundTruth::read(dir + "/groundtruth"));
    rec.gt_index_.assign(rec.frames_.size(), -1);
    std::size_t g = 0;
    for (std::size_t i = 0; i < rec.frames_.size(); ++i) {
      while (g < gt->frames.size() && gt->frames[g].frame < rec.frames_[i].frame) ++g;
      if (g < gt->frames.size() && gt->frames[g].frame == rec.frames_[i].frame)
        rec.gt_index_[i] = static_cast<long>(g);
    }
    rec.groundtruth_ = std::move(gt);
  }
  return rec;
}

long Recording::indexOf(long frame) const {
  std::size_t lo = 0, hi = frames_.size();
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (frames_[mid].frame < frame)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo < frames_.size() && frames_[lo].frame == frame ? static_cast<long>(lo) : -1;
}

void Recording::checkIndex(std::size_t i, int cam) const {
  if (i >= frames_.size())
    throw std::out_of_range("recording: frame row " + std::to_string(i) + " of " +
                            std::to_string(frames_.size()));
  if (cam < 0 || static_cast<std::size_t>(cam) >= rig_.cameras.size())
    throw std::out_of_range("recording: camera " + std::to_string(cam) + " of " +
                            std::to_string(rig_.cameras.size()));
}

std::string Recording::depthPath(std::size_t i, int cam) const {
  checkIndex(i, cam);
  return depthImagePath(dir_, rig_.cameras[static_cast<std::size_t>(cam)].name, frames_[i].frame);
}

void Recording::depth(std::size_t i, int cam, cv::Mat& out) const {
  const std::string path = depthPath(i, cam);
  const auto& in = rig_.cameras[static_cast<std::size_t>(cam)].intrinsics;
  readDepthPng(path, out, in.width, in.height, frames_[i].frame);
}

cv::Mat Recording::depth(std::size_t i, int cam) const {
  cv::Mat out;
  depth(i, cam, out);
  return out;
}

std::optional<std::string> Recording::openPosePath(std::size_t i, int cam) const {
  checkIndex(i, cam);
  std::string path =
      io::openPosePath(dir_, rig_.cameras[static_cast<std::size_t>(cam)].name, frames_[i].frame);
  if (!fs::exists(path)) return std::nullopt;
  return path;
}

std::optional<std::string> Recording::keypoints3dPath(std::size_t i) const {
  checkIndex(i, 0);
  std::string path = io::keypoints3dPath(dir_, frames_[i].frame);
  if (!fs::exists(path)) return std::nullopt;
  return path;
}

void Recording::jointState(std::size_t i, VecX& q) const {
  checkIndex(i, 0);
  const double t = frames_[i].t;
  const double gap = joints_.sampleGap(t);
  if (max_joint_gap_ > 0.0 && gap > max_joint_gap_)
    throw InputError("joint states missing: no sample for " + detail::formatDouble(gap) +
                         " s around t = " + detail::formatDouble(t) + " s (more than " +
                         detail::formatDouble(kMaxJointGap) + " median sample intervals)",
                     dir_ + "/robot/joint_states.csv", frames_[i].frame, "t");
  joints_.at(t, q);
}

VecX Recording::jointState(std::size_t i) const {
  VecX q;
  jointState(i, q);
  return q;
}

const GroundTruth& Recording::groundTruth() const {
  if (!groundtruth_) throw std::logic_error("recording " + dir_ + " has no ground truth");
  return *groundtruth_;
}

const GroundTruthFrame* Recording::groundTruth(std::size_t i) const {
  checkIndex(i, 0);
  if (!groundtruth_ || gt_index_[i] < 0) return nullptr;
  return &groundtruth_->frames[static_cast<std::size_t>(gt_index_[i])];
}

// ---------------------------------------------------------------- writer

RecordingWriter::RecordingWriter(const std::string& dir, const Rig& rig,
                                 const std::vector<std::string>& joint_names, bool overwrite)
    : dir_(dir), rig_(rig), joint_names_(joint_names) {
  JointStates check(joint_names);  // validates the names
  if (joint_names.empty()) throw std::invalid_argument("recording writer: no joint names");
  if (fs::exists(dir)) {
    if (!fs::is_directory(dir)) throw InputError("exists and is not a folder", dir);
    if (!fs::is_empty(dir)) {
      if (!overwrite) throw InputError("output folder is not empty (use overwrite / --force)", dir);
      for (const char* sub : {"cameras", "keypoints3d", "robot", "groundtruth"})
        fs::remove_all(fs::path(dir) / sub);
      fs::remove(fs::path(dir) / "frames.csv");
      fs::remove(fs::path(dir) / "rig.yaml");
    }
  }
  fs::create_directories(dir + "/robot");
  for (const auto& cam : rig_.cameras)
    if (cam.has_depth) fs::create_directories(dir + "/cameras/" + cam.name + "/depth");
  writeRig(rig_, dir + "/rig.yaml");
  joints_csv_ = std::make_unique<std::ofstream>(dir + "/robot/joint_states.csv", std::ios::binary);
  if (!*joints_csv_) throw std::runtime_error("cannot write " + dir + "/robot/joint_states.csv");
  *joints_csv_ << check.csvHeader() << std::flush;
}

RecordingWriter::~RecordingWriter() {
  // A recording without frames still gets a valid frames.csv (header only).
  if (first_frame_) {
    try {
      writeFramesHeader(false);
    } catch (...) {
    }
  }
}

void RecordingWriter::writeFramesHeader(bool with_cameras) {
  frames_with_cameras_ = with_cameras;
  frames_csv_ = std::make_unique<std::ofstream>(dir_ + "/frames.csv", std::ios::binary);
  if (!*frames_csv_) throw std::runtime_error("cannot write " + dir_ + "/frames.csv");
  *frames_csv_ << "frame,t";
  if (frames_with_cameras_)
    for (const auto& cam : rig_.cameras) *frames_csv_ << ",t_" << cam.name;
  *frames_csv_ << "\n" << std::flush;
  first_frame_ = false;
}

void RecordingWriter::addFrame(const FrameRecord& r) {
  if (!r.t_camera.empty() && r.t_camera.size() != rig_.cameras.size())
    throw std::invalid_argument("frames.csv: t_camera needs one time per camera");
  if (first_frame_) writeFramesHeader(!r.t_camera.empty());
  if (frames_with_cameras_ != !r.t_camera.empty())
    throw std::invalid_argument("frames.csv: every row needs per-camera times or none");
  if (r.frame <= last_frame_)
    throw std::invalid_argument("frames.csv: frame numbers must increase (" +
                                std::to_string(r.frame) + " after " + std::to_string(last_frame_) +
                                ")");
  last_frame_ = r.frame;
  std::string line = std::to_string(r.frame) + ",";
  detail::appendDouble(line, r.t);
  for (double t : r.t_camera) {
    line += ',';
    detail::appendDouble(line, t);
  }
  *frames_csv_ << line << "\n" << std::flush;
}

void RecordingWriter::writeDepth(long frame, int cam, const cv::Mat& depth) {
  if (cam < 0 || static_cast<std::size_t>(cam) >= rig_.cameras.size())
    throw std::out_of_range("writeDepth: camera " + std::to_string(cam));
  const auto& c = rig_.cameras[static_cast<std::size_t>(cam)];
  if (depth.cols != c.intrinsics.width || depth.rows != c.intrinsics.height)
    throw std::invalid_argument("writeDepth: image size differs from camera " + c.name);
  writeDepthPng(depthImagePath(dir_, c.name, frame), depth);
}

void RecordingWriter::writeOpenPose(long frame, int cam,
                                    const std::vector<OpenPosePerson>& people) {
  if (cam < 0 || static_cast<std::size_t>(cam) >= rig_.cameras.size())
    throw std::out_of_range("writeOpenPose: camera " + std::to_string(cam));
  const std::string& name = rig_.cameras[static_cast<std::size_t>(cam)].name;
  fs::create_directories(dir_ + "/cameras/" + name + "/openpose");
  writeOpenPoseJson(io::openPosePath(dir_, name, frame), people);
}

void RecordingWriter::writeKeypoints3d(long frame, const std::vector<OpenPosePerson>& people) {
  fs::create_directories(dir_ + "/keypoints3d");
  writeOpenPoseJson(io::keypoints3dPath(dir_, frame), people);
}

void RecordingWriter::addJointState(double t, const VecX& q) {
  if (q.size() != static_cast<Eigen::Index>(joint_names_.size()) || !q.allFinite() ||
      !std::isfinite(t))
    throw std::invalid_argument("joint_states.csv: sample needs " +
                                std::to_string(joint_names_.size()) + " finite values");
  if (have_joint_ && !(t > last_joint_t_))
    throw std::invalid_argument("joint_states.csv: times must increase");
  have_joint_ = true;
  last_joint_t_ = t;
  *joints_csv_ << JointStates::csvRow(t, q) << std::flush;
}

void RecordingWriter::beginGroundTruth(const GroundTruthInfo& info) {
  if (groundtruth_) throw std::logic_error("beginGroundTruth called twice");
  groundtruth_ = std::make_unique<GroundTruthWriter>(dir_ + "/groundtruth", info);
}

void RecordingWriter::addGroundTruth(const GroundTruthFrame& frame) {
  if (!groundtruth_) throw std::logic_error("addGroundTruth before beginGroundTruth");
  groundtruth_->write(frame);
}

}  // namespace sepmon::io
