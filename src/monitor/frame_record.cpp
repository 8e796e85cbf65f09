#include "sepmon/monitor/frame_record.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <tuple>

#include "sepmon/common/error.hpp"

namespace sepmon::monitor {
namespace {

using nlohmann::json;

// JSON has no NaN/inf: non-finite numbers become null.
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json vec(const Vec3& v) { return json::array({number(v.x()), number(v.y()), number(v.z())}); }
json optionalDistance(double v) { return v < 0.0 ? json(nullptr) : number(v); }

struct Reader {
  const json& j;
  const std::string& file;
  long line;

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(what, file + ":" + std::to_string(line), -1, field);
  }
  const json& at(const json& obj, const std::string& key) const {
    auto it = obj.find(key);
    if (it == obj.end()) fail(key, "missing key");
    return *it;
  }
  double num(const json& obj, const std::string& key, double if_null = 0.0) const {
    const json& v = at(obj, key);
    if (v.is_null()) return if_null;
    if (!v.is_number()) fail(key, "not a number");
    return v.get<double>();
  }
  std::string str(const json& obj, const std::string& key) const {
    const json& v = at(obj, key);
    if (!v.is_string()) fail(key, "not a string");
    return v.get<std::string>();
  }
  Vec3 vec3(const json& obj, const std::string& key) const {
    const json& v = at(obj, key);
    if (!v.is_array() || v.size() != 3) fail(key, "not an array of 3 numbers");
    Vec3 out;
    for (int i = 0; i < 3; ++i) out[i] = v[i].is_number() ? v[i].get<double>() : std::nan("");
    return out;
  }
  std::pair<double, double> interval(const json& obj, const std::string& key) const {
    const json& v = at(obj, key);
    if (v.is_null()) return {0.0, 0.0};
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      fail(key, "not an interval [lo, hi]");
    return {v[0].get<double>(), v[1].get<double>()};
  }
};

}  // namespace

std::string toJsonLine(const FrameRecord& r) {
  json j;
  j["schema"] = "sepmon.frame/1";
  j["frame"] = r.frame;
  j["t"] = number(r.t);
  j["verdict"] = toString(r.verdict);
  j["reason"] = r.reason;
  j["evidence_complete"] = r.evidence_complete;
  const auto distanceOrNull = [&](double v) { return r.has_distance ? number(v) : json(nullptr); };
  j["d"] = distanceOrNull(r.d);
  j["u_d"] = distanceOrNull(r.u_d);
  j["interval"] = r.has_distance ? json::array({number(r.lo), number(r.hi)}) : json(nullptr);
  j["interval_shortest"] =
      r.has_distance ? json::array({number(r.shortest_lo), number(r.shortest_hi)}) : json(nullptr);
  j["lambda"] = number(r.lambda);
  j["p_violation"] = distanceOrNull(r.p_violation);
  j["p_method"] = r.p_method;
  j["d_exact"] = optionalDistance(r.d_exact);
  j["d_cloud"] = optionalDistance(r.d_cloud);
  j["closest"] = r.has_distance ? json{{"link", r.closest_link},
                                       {"segment", r.closest_segment},
                                       {"p_robot", vec(r.p_robot)},
                                       {"p_human", vec(r.p_human)}}
                                : json(nullptr);
  json links = json::array();
  for (const LinkRecord& l : r.links)
    links.push_back({{"name", l.name},
                     {"d", number(l.d)},
                     {"u_d", number(l.u_d)},
                     {"interval", json::array({number(l.lo), number(l.hi)})}});
  j["links"] = links;
  json segments = json::array();
  for (const SegmentRecord& s : r.segments)
    segments.push_back(
        {{"name", s.name}, {"length", optionalDistance(s.length)}, {"u", optionalDistance(s.u)}});
  j["segments"] = segments;
  j["guf"] = r.has_distance ? json{{"u", number(r.guf.u)},
                                   {"interval", json::array({number(r.guf.lo), number(r.guf.hi)})},
                                   {"validated", r.guf.validated}}
                            : json(nullptr);
  j["keypoints_valid"] = r.keypoints_valid;
  j["keypoints_total"] = r.keypoints_total;
  j["person"] = r.person;
  j["person_reason"] = r.person_reason;
  j["robot_speed"] = number(r.robot_speed);
  j["mc_trials"] = r.mc_trials;
  j["link_trials"] = r.link_trials;
  j["latency_ms"] = number(r.latency_ms);
  j["faults"] = r.faults;
  // Fault texts can quote bytes of a corrupt input file: invalid UTF-8 becomes U+FFFD instead
  // of an exception that would end the run (found by fuzzing, issue 9).
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

FrameRecord frameRecordFromJson(const std::string& line, const std::string& file, long line_no) {
  json j;
  try {
    j = json::parse(line);
  } catch (const json::exception& e) {
    throw InputError(std::string("malformed JSON: ") + e.what(),
                     file + ":" + std::to_string(line_no));
  }
  const Reader rd{j, file, line_no};
  if (!j.is_object()) rd.fail("", "a record must be a JSON object");
  if (rd.str(j, "schema") != "sepmon.frame/1") rd.fail("schema", "unsupported schema");
  FrameRecord r;
  r.frame = static_cast<long>(rd.num(j, "frame"));
  r.t = rd.num(j, "t");
  try {
    r.verdict = verdictFromString(rd.str(j, "verdict"));
  } catch (const std::invalid_argument& e) {
    rd.fail("verdict", e.what());
  }
  r.reason = rd.str(j, "reason");
  {
    const json& e = rd.at(j, "evidence_complete");
    if (!e.is_boolean()) rd.fail("evidence_complete", "must be true or false");
    r.evidence_complete = e.get<bool>();
  }
  r.has_distance = !rd.at(j, "d").is_null();
  if (r.has_distance) {
    r.d = rd.num(j, "d");
    r.u_d = rd.num(j, "u_d");
    std::tie(r.lo, r.hi) = rd.interval(j, "interval");
    std::tie(r.shortest_lo, r.shortest_hi) = rd.interval(j, "interval_shortest");
    r.p_violation = rd.num(j, "p_violation");
    const json& c = rd.at(j, "closest");
    r.closest_link = rd.str(c, "link");
    r.closest_segment = rd.str(c, "segment");
    r.p_robot = rd.vec3(c, "p_robot");
    r.p_human = rd.vec3(c, "p_human");
    const json& g = rd.at(j, "guf");
    r.guf.u = rd.num(g, "u");
    std::tie(r.guf.lo, r.guf.hi) = rd.interval(g, "interval");
    r.guf.validated = rd.at(g, "validated").get<bool>();
  }
  r.lambda = rd.num(j, "lambda");
  r.p_method = rd.str(j, "p_method");
  r.d_exact = rd.num(j, "d_exact", -1.0);
  r.d_cloud = rd.num(j, "d_cloud", -1.0);
  for (const json& l : rd.at(j, "links")) {
    LinkRecord link;
    link.name = rd.str(l, "name");
    link.d = rd.num(l, "d");
    link.u_d = rd.num(l, "u_d");
    std::tie(link.lo, link.hi) = rd.interval(l, "interval");
    r.links.push_back(link);
  }
  for (const json& s : rd.at(j, "segments")) {
    r.segments.push_back({rd.str(s, "name"), rd.num(s, "length", -1.0), rd.num(s, "u", -1.0)});
  }
  r.keypoints_valid = static_cast<int>(rd.num(j, "keypoints_valid"));
  r.keypoints_total = static_cast<int>(rd.num(j, "keypoints_total"));
  r.person = static_cast<int>(rd.num(j, "person", -1));
  r.person_reason = rd.str(j, "person_reason");
  r.robot_speed = rd.num(j, "robot_speed");
  r.mc_trials = static_cast<long>(rd.num(j, "mc_trials"));
  r.link_trials = static_cast<long>(rd.num(j, "link_trials", 0.0));  // absent before 2026-12
  r.latency_ms = rd.num(j, "latency_ms");
  for (const json& f : rd.at(j, "faults")) r.faults.push_back(f.get<std::string>());
  return r;
}

std::vector<FrameRecord> readFrameRecords(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open results file", path);
  std::vector<FrameRecord> records;
  std::string line;
  long line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    records.push_back(frameRecordFromJson(line, path, line_no));
  }
  return records;
}

}  // namespace sepmon::monitor
