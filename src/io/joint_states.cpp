// robot/joint_states.csv: reading, writing and interpolation in time.
#include "sepmon/io/joint_states.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <fstream>
#include <set>
#include <stdexcept>

#include "sepmon/common/error.hpp"
#include "text_format.hpp"

namespace sepmon::io {

JointStates::JointStates(std::vector<std::string> names) : names_(std::move(names)) {
  std::set<std::string> seen;
  for (const auto& n : names_) {
    if (n.empty()) throw std::invalid_argument("joint states: empty joint name");
    if (n == "t") throw std::invalid_argument("joint states: a joint may not be called 't'");
    if (!seen.insert(n).second)
      throw std::invalid_argument("joint states: duplicate joint name '" + n + "'");
  }
}

Eigen::Map<const VecX> JointStates::sample(std::size_t i) const {
  assert(i < t_.size());
  return Eigen::Map<const VecX>(q_.data() + i * names_.size(), numJoints());
}

void JointStates::add(double t, const VecX& q) {
  if (q.size() == numJoints() && !q.allFinite())
    throw std::invalid_argument("joint states: non-finite sample");
  append(t, q);
}

void JointStates::append(double t, const VecX& q) {
  if (q.size() != numJoints())
    throw std::invalid_argument("joint states: sample has " + std::to_string(q.size()) +
                                " values, expected " + std::to_string(numJoints()));
  if (!std::isfinite(t)) throw std::invalid_argument("joint states: non-finite time");
  if (!t_.empty() && !(t > t_.back()))
    throw std::invalid_argument("joint states: time " + detail::formatDouble(t) +
                                " is not after the previous sample " +
                                detail::formatDouble(t_.back()));
  t_.push_back(t);
  q_.insert(q_.end(), q.data(), q.data() + q.size());
}

void JointStates::at(double t, VecX& q, double tolerance) const {
  if (t_.empty()) throw std::out_of_range("joint states: no samples");
  if (t < t_.front() - tolerance || t > t_.back() + tolerance)
    throw std::out_of_range("joint states: t = " + detail::formatDouble(t) +
                            " s outside the samples [" + detail::formatDouble(t_.front()) + ", " +
                            detail::formatDouble(t_.back()) + "] s");
  if (q.size() != numJoints()) q.resize(numJoints());
  const auto n = static_cast<std::size_t>(numJoints());
  const auto hi = std::lower_bound(t_.begin(), t_.end(), t);
  if (hi == t_.end()) {
    q = sample(t_.size() - 1);
    return;
  }
  const std::size_t i = static_cast<std::size_t>(hi - t_.begin());
  if (*hi == t || i == 0) {
    q = sample(i);
    return;
  }
  const double w = (t - t_[i - 1]) / (t_[i] - t_[i - 1]);
  for (std::size_t j = 0; j < n; ++j)
    q[static_cast<Eigen::Index>(j)] = (1.0 - w) * q_[(i - 1) * n + j] + w * q_[i * n + j];
}

double JointStates::sampleGap(double t) const {
  const auto hi = std::lower_bound(t_.begin(), t_.end(), t);
  if (hi == t_.begin() || hi == t_.end() || *hi == t) return 0.0;
  return *hi - *(hi - 1);
}

double JointStates::medianInterval() const {
  if (t_.size() < 2) return 0.0;
  std::vector<double> dt(t_.size() - 1);
  for (std::size_t i = 1; i < t_.size(); ++i) dt[i - 1] = t_[i] - t_[i - 1];
  const auto mid = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
  std::nth_element(dt.begin(), mid, dt.end());
  return *mid;
}

VecX JointStates::at(double t) const {
  VecX q(numJoints());
  at(t, q);
  return q;
}

JointStates JointStates::reordered(const std::vector<std::string>& names) const {
  std::vector<std::size_t> column;
  for (const auto& name : names) {
    const auto it = std::find(names_.begin(), names_.end(), name);
    if (it == names_.end())
      throw std::invalid_argument("joint states: no column for joint '" + name + "'");
    column.push_back(static_cast<std::size_t>(it - names_.begin()));
  }
  JointStates out(names);
  out.t_ = t_;
  out.q_.resize(t_.size() * names.size());
  for (std::size_t i = 0; i < t_.size(); ++i)
    for (std::size_t j = 0; j < names.size(); ++j)
      out.q_[i * names.size() + j] = q_[i * names_.size() + column[j]];
  return out;
}

std::string JointStates::csvHeader() const {
  std::string out = "t";
  for (const auto& n : names_) out += "," + n;
  return out + "\n";
}

std::string JointStates::csvRow(double t, const VecX& q) {
  std::string out;
  detail::appendDouble(out, t);
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    out += ',';
    detail::appendDouble(out, q[j]);
  }
  return out + "\n";
}

void JointStates::writeCsv(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << csvHeader();
  for (std::size_t i = 0; i < t_.size(); ++i) out << csvRow(t_[i], sample(i));
  if (!out) throw std::runtime_error("write failed: " + path);
}

JointStates JointStates::readCsv(const std::string& path) {
  const auto table = detail::CsvTable::read(path);
  if (table.header.empty() || table.header[0] != "t")
    throw InputError("the first column must be 't'", path, -1, "t");
  JointStates out;
  try {
    out = JointStates(std::vector<std::string>(table.header.begin() + 1, table.header.end()));
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what(), path, -1, "header");
  }
  if (out.numJoints() == 0) throw InputError("no joint columns", path, -1, "header");
  VecX q(out.numJoints());
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const double t = table.number(r, 0);
    for (int j = 0; j < out.numJoints(); ++j) q[j] = table.number(r, j + 1);
    try {
      out.append(t, q);
    } catch (const std::invalid_argument& e) {
      throw InputError(e.what(), path, -1, "line " + std::to_string(table.line[r]));
    }
  }
  return out;
}

bool JointStates::operator==(const JointStates& other) const {
  return names_ == other.names_ && t_ == other.t_ && q_ == other.q_;
}

}  // namespace sepmon::io
