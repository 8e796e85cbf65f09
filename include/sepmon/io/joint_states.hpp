#pragma once
// Robot joint states of a recording (robot/joint_states.csv: t,<joint names...>), sampled at
// the robot's own rate and read at any frame time by linear interpolation.
#include <string>
#include <vector>

#include "sepmon/common/types.hpp"

namespace sepmon::io {

class JointStates {
 public:
  JointStates() = default;
  /// Throws std::invalid_argument on an empty or duplicate joint name.
  explicit JointStates(std::vector<std::string> names);

  const std::vector<std::string>& names() const { return names_; }
  int numJoints() const { return static_cast<int>(names_.size()); }
  std::size_t size() const { return t_.size(); }
  bool empty() const { return t_.empty(); }
  double time(std::size_t i) const { return t_[i]; }
  /// Joint values of sample i (rad or m, in names() order).
  Eigen::Map<const VecX> sample(std::size_t i) const;

  /// Appends a sample; t must be strictly greater than the last one and q finite of size
  /// numJoints() (std::invalid_argument otherwise).
  void add(double t, const VecX& q);

  /// q at time t: the exact row when t is a sample time, else linear interpolation between
  /// the neighbours. Throws std::out_of_range when t lies outside [time(0), time(size-1)]
  /// by more than `tolerance` s (then the end row is used). Does not allocate when q already
  /// has numJoints() entries.
  void at(double t, VecX& q, double tolerance = 1e-9) const;
  VecX at(double t) const;

  /// The same samples with columns in `names` order (e.g. a RobotModel's movable joints).
  /// Throws std::invalid_argument naming a joint that is absent.
  JointStates reordered(const std::vector<std::string>& names) const;

  /// The time (s) between the two samples that at(t) blends: 0 when t is a sample time or
  /// outside the samples. A long one means samples are missing around t.
  double sampleGap(double t) const;
  /// Median time between consecutive samples (s); 0 with fewer than two samples. Allocates.
  double medianInterval() const;
  /// Reads robot/joint_states.csv; sepmon::InputError names the file, line and column. Joint
  /// values that are nan or inf in the file are kept as recorded (a driver's fault belongs to
  /// the frames it reaches: at() returns a non-finite q there); times must be finite.
  static JointStates readCsv(const std::string& path);
  void writeCsv(const std::string& path) const;
  /// The header and one row as written to the CSV (used for streaming writes).
  std::string csvHeader() const;
  static std::string csvRow(double t, const VecX& q);

  bool operator==(const JointStates& other) const;

 private:
  void append(double t, const VecX& q);  // add() without the finiteness check of q
  std::vector<std::string> names_;
  std::vector<double> t_;
  std::vector<double> q_;  // row-major, size() x numJoints()
};

}  // namespace sepmon::io
