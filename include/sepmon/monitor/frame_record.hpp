#pragma once
// One monitor output record per frame (JSON Lines, schema "sepmon.frame/1", docs/formats.md).
#include <string>
#include <vector>

#include "sepmon/common/types.hpp"
#include "sepmon/monitor/safety.hpp"

namespace sepmon::monitor {

struct LinkRecord {
  std::string name;
  double d = 0.0;             // nominal distance of this link, m
  double u_d = 0.0;           // standard uncertainty, m
  double lo = 0.0, hi = 0.0;  // 95 % probabilistically symmetric coverage interval, m
};

struct SegmentRecord {
  std::string name;
  double length = -1.0;  // measured length this frame, m (< 0: a keypoint missing)
  double u = -1.0;       // Type B tracking uncertainty over the window, m (< 0: not yet)
};

struct GufRecord {
  double u = 0.0;
  double lo = 0.0, hi = 0.0;
  bool validated = false;  // JCGM 101 §8 against the MCM at the configured ndig
};

struct FrameRecord {
  long frame = 0;
  double t = 0.0;  // s
  Verdict verdict = Verdict::kUnknown;
  std::string reason;
  bool has_distance = false;  // false: no distance could be computed (d, u_d, … are null)
  // Every evidence check of the frame passed (fresh input from every camera, robot state,
  // person, the segments near the robot, Type B past warm-up): the interval is a claim.
  bool evidence_complete = false;
  double d = 0.0, u_d = 0.0, lo = 0.0, hi = 0.0;
  double shortest_lo = 0.0, shortest_hi = 0.0;
  double lambda = 0.0;
  double p_violation = 0.0;     // P(d <= λ)
  std::string p_method = "mc";  // "mc" or "gaussian_tail" when below 1/M
  double d_exact = -1.0;        // FCL on nominal inputs with the URDF's geometry, m (< 0: n/a)
  double d_cloud = -1.0;        // conservative cloud distance, m (< 0: n/a)
  std::string closest_link, closest_segment;
  Vec3 p_robot = Vec3::Zero(), p_human = Vec3::Zero();
  std::vector<LinkRecord> links;
  std::vector<SegmentRecord> segments;
  GufRecord guf;
  int keypoints_valid = 0, keypoints_total = 0;
  int person = -1;  // index of the chosen person in the detections
  std::string person_reason;
  double robot_speed = 0.0;  // m/s used for λ
  long mc_trials = 0;
  long link_trials = 0;  // trials behind `links` (the first of the M)
  double latency_ms = 0.0;
  std::vector<std::string> faults;
};

/// One line of JSON (no newline).
std::string toJsonLine(const FrameRecord& record);
/// Parses one line; throws sepmon::InputError naming `file`, the line and the field.
FrameRecord frameRecordFromJson(const std::string& line, const std::string& file, long line_no);
/// Reads a whole JSON Lines file (blank lines skipped).
std::vector<FrameRecord> readFrameRecords(const std::string& path);

}  // namespace sepmon::monitor
