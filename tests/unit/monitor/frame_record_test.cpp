#include "sepmon/monitor/frame_record.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "sepmon/common/error.hpp"

namespace sepmon::monitor {
namespace {

FrameRecord sampleRecord() {
  FrameRecord r;
  r.frame = 42;
  r.t = 1.4;
  r.verdict = Verdict::kWarning;
  r.reason = "skeleton: interval lower end within margin";
  r.has_distance = true;
  r.evidence_complete = true;
  r.d = 0.81;
  r.u_d = 0.012;
  r.lo = 0.787;
  r.hi = 0.834;
  r.shortest_lo = 0.786;
  r.shortest_hi = 0.833;
  r.lambda = 0.7;
  r.p_violation = 1e-5;
  r.d_exact = 0.805;
  r.d_cloud = 0.79;
  r.closest_link = "forearm_link";
  r.closest_segment = "right_forearm";
  r.p_robot = Vec3(0.1, 0.2, 0.3);
  r.p_human = Vec3(0.4, 0.5, 0.6);
  r.links.push_back({"forearm_link", 0.81, 0.012, 0.787, 0.834});
  r.segments.push_back({"right_forearm", 0.27, 0.008});
  r.segments.push_back({"left_shank", -1.0, -1.0});
  r.guf = {0.0119, 0.787, 0.833, true};
  r.keypoints_valid = 23;
  r.keypoints_total = 25;
  r.person = 1;
  r.person_reason = "continuity";
  r.robot_speed = 0.5;
  r.mc_trials = 100000;
  r.link_trials = 10000;
  r.latency_ms = 7.5;
  r.faults = {"cam1 late"};
  return r;
}

TEST(FrameRecordTest, RoundTripsThroughJson) {
  const FrameRecord a = sampleRecord();
  const FrameRecord b = frameRecordFromJson(toJsonLine(a), "x.jsonl", 1);
  EXPECT_EQ(b.frame, a.frame);
  EXPECT_EQ(b.verdict, a.verdict);
  EXPECT_EQ(b.reason, a.reason);
  EXPECT_TRUE(b.evidence_complete);
  EXPECT_DOUBLE_EQ(b.d, a.d);
  EXPECT_DOUBLE_EQ(b.lo, a.lo);
  EXPECT_DOUBLE_EQ(b.hi, a.hi);
  EXPECT_DOUBLE_EQ(b.shortest_lo, a.shortest_lo);
  EXPECT_DOUBLE_EQ(b.p_violation, a.p_violation);
  EXPECT_EQ(b.closest_segment, a.closest_segment);
  EXPECT_TRUE(b.p_human.isApprox(a.p_human));
  ASSERT_EQ(b.links.size(), 1u);
  EXPECT_DOUBLE_EQ(b.links[0].hi, 0.834);
  EXPECT_EQ(b.link_trials, 10000);
  ASSERT_EQ(b.segments.size(), 2u);
  EXPECT_LT(b.segments[1].length, 0.0);
  EXPECT_TRUE(b.guf.validated);
  EXPECT_EQ(b.faults, a.faults);
  EXPECT_EQ(toJsonLine(b), toJsonLine(a));
}

TEST(FrameRecordTest, AFrameWithoutDistanceWritesNulls) {
  FrameRecord r;
  r.frame = 3;
  r.verdict = Verdict::kUnknown;
  r.reason = "cam0 dropout";
  const std::string line = toJsonLine(r);
  EXPECT_NE(line.find("\"d\":null"), std::string::npos);
  EXPECT_NE(line.find("\"interval\":null"), std::string::npos);
  const FrameRecord back = frameRecordFromJson(line, "x.jsonl", 1);
  EXPECT_FALSE(back.has_distance);
  EXPECT_EQ(back.verdict, Verdict::kUnknown);
}

TEST(FrameRecordTest, MalformedLinesNameTheFileLineAndField) {
  try {
    frameRecordFromJson("{\"schema\":\"sepmon.frame/1\",\"frame\":1}", "run.jsonl", 7);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.jsonl:7"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'t'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(frameRecordFromJson("{\"schema\":", "run.jsonl", 2), InputError);
  std::string bad = toJsonLine(sampleRecord());
  bad.replace(bad.find("WARNING"), 7, "MAYBE");
  EXPECT_THROW(frameRecordFromJson(bad, "run.jsonl", 3), InputError);
}

TEST(FrameRecordTest, ReadsAJsonLinesFileSkippingBlankLines) {
  const std::string path = ::testing::TempDir() + "/records.jsonl";
  {
    std::ofstream out(path);
    out << toJsonLine(sampleRecord()) << "\n\n" << toJsonLine(sampleRecord()) << "\n";
  }
  EXPECT_EQ(readFrameRecords(path).size(), 2u);
  std::remove(path.c_str());
  EXPECT_THROW(readFrameRecords(path), InputError);
}

}  // namespace
}  // namespace sepmon::monitor
