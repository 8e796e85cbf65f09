// Faults in the recording itself (not injected): every fault kind of issue 9 written into the
// files of a simulated recording, then `sepmon monitor` on it. For each faulty frame: the
// verdict is UNKNOWN or UNSAFE (never SAFE or WARNING), a fault names what went wrong, the run
// goes on to the last frame and the summary counts the frame. Also: a person who leaves and
// comes back, a second person, keypoints hidden by the robot, and SIGINT / SIGTERM mid-run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_support.hpp"
#include "sepmon/io/depth_png.hpp"
#include "sepmon/monitor/frame_record.hpp"
#include "sepmon/sim/scenario.hpp"
#include "sepmon/sim/simulator.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using sepmon::monitor::FrameRecord;
using sepmon::monitor::permitsMotion;
using sepmon::monitor::Verdict;

namespace {

constexpr long kFrames = 36;

std::string frameName(long frame, const char* suffix) {
  char name[32];
  std::snprintf(name, sizeof name, "%06ld%s", frame, suffix);
  return name;
}

// The first fault of `r` that contains `text` and was found by the monitor (not an
// "injected …" note); "" when none.
std::string detectedFault(const FrameRecord& r, const std::string& text) {
  for (const std::string& f : r.faults)
    if (f.rfind("injected ", 0) != 0 && f.find(text) != std::string::npos) return f;
  return {};
}

json readJson(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}
void writeJson(const std::string& path, const json& j) { std::ofstream(path) << j.dump(); }

// Rewrites a CSV file line by line: edit(line_index, line) returns the new line, or "\x7f" to
// drop it (line 0 is the header).
void editCsv(const std::string& path, const std::function<std::string(long, std::string)>& edit) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  in.close();
  std::ofstream out(path);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string edited = edit(static_cast<long>(i), lines[i]);
    if (edited != "\x7f") out << edited << "\n";
  }
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  return out;
}
std::string joinCsv(const std::vector<std::string>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
  return out;
}

class FaultsCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(sepmon::test::freshProcessDir("sepmon_faults_cli"));
    sepmon::sim::Simulator approach(
        sepmon::sim::loadScenario(SEPMON_SOURCE_DIR "/data/scenarios/approach_and_reach.yaml"));
    approach.run(*dir_ + "/approach", kFrames, true);
    // Short warm-ups, so that from frame 4 on the frames of the far-away person are SAFE in the
    // unmodified recording: a fault, not the warm-up, has to be what takes SAFE away.
    std::ofstream(*dir_ + "/fast_warmup.yaml")
        << "keypoints: {warmup_frames: 3, window_frames: 30}\nperception: {background_frames: 3}\n";
    baseline_ = new std::vector<FrameRecord>(monitor(*dir_ + "/approach", "baseline"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete baseline_;
  }

  // A copy of the simulated recording to edit.
  static std::string copyOf(const std::string& source, const std::string& name) {
    const std::string to = *dir_ + "/" + name;
    fs::remove_all(to);
    fs::copy(source, to, fs::copy_options::recursive);
    return to;
  }
  static std::vector<FrameRecord> monitor(const std::string& rec, const std::string& name) {
    const std::string out = *dir_ + "/" + name + ".jsonl";
    const int code = sepmon::test::runSepmon("monitor " + rec + " --trials 2000 --quiet --config " +
                                                 *dir_ + "/fast_warmup.yaml --out " + out,
                                             *dir_ + "/" + name + ".txt");
    EXPECT_EQ(code, 0) << sepmon::test::readText(*dir_ + "/" + name + ".txt");
    return sepmon::monitor::readFrameRecords(out);
  }
  static json summary(const std::string& name) {
    return readJson(*dir_ + "/" + name + ".jsonl.summary.json");
  }
  static std::string openPose(const std::string& rec, const std::string& cam, long frame) {
    return rec + "/cameras/" + cam + "/openpose/" + frameName(frame, "_keypoints.json");
  }

  static std::string* dir_;
  static std::vector<FrameRecord>* baseline_;
};
std::string* FaultsCliTest::dir_ = nullptr;
std::vector<FrameRecord>* FaultsCliTest::baseline_ = nullptr;

TEST_F(FaultsCliTest, TheUnmodifiedRecordingIsSafeAfterTheWarmUp) {
  // What the other tests take away: frames 4..35 of the far-away person permit motion.
  ASSERT_EQ(baseline_->size(), static_cast<std::size_t>(kFrames));
  long permitted = 0;
  for (const FrameRecord& r : *baseline_) {
    EXPECT_TRUE(r.faults.empty() || r.frame < 4) << "frame " << r.frame << ": " << r.faults[0];
    permitted += permitsMotion(r.verdict) ? 1 : 0;
  }
  EXPECT_GE(permitted, kFrames - 4 - 2);
}

TEST_F(FaultsCliTest, EveryFaultInTheFilesMakesItsFrameUnknownAndTheRunGoesOn) {
  const std::string rec = copyOf(*dir_ + "/approach", "faulty");
  const std::string depth_left = rec + "/cameras/cam_left/depth/";
  const std::string depth_right = rec + "/cameras/cam_right/depth/";
  // frame -> what the monitor must say about it.
  const std::map<long, std::string> expected = {
      {6, "cam_left: no depth (" + depth_left + frameName(6, ".png") +
              ": frame 6: depth image missing"},
      {8, "cam_right: stalled"},
      {10, "cam_left: frame time"},
      {12, "is 424x240"},                          // wrong size
      {14, "must be 16-bit single channel"},       // wrong type (8-bit PNG)
      {16, "cannot decode the depth image"},       // corrupt PNG (truncated)
      {18, frameName(18, "_keypoints.json")},      // truncated OpenPose file
      {20, "pose_keypoints_2d"},                   // wrong array length
      {22, frameName(22, "_keypoints.json")},      // NaN literal in the keypoints
      {24, frameName(24, "_keypoints.json")},      // 1e999 (inf) in the keypoints
      {26, "'shoulder_pan_joint' is not finite"},  // nan in joint_states.csv
      {28, "'wrist_2_joint' is not finite"},       // inf in joint_states.csv
      {30, "'elbow_joint' = 4 outside"},           // out of the joint's limits
      {32, "joint states missing"},                // rows of frames 32, 33 removed
      {33, "joint states missing"},
      {34, frameName(34, "_keypoints.json")},  // bytes that are not UTF-8 (quoted in the fault)
  };
  // Depth: dropout (file gone), wrong size, wrong type, corrupt.
  fs::remove(depth_left + frameName(6, ".png"));
  sepmon::io::writeDepthPng(depth_left + frameName(12, ".png"),
                            cv::Mat(240, 424, CV_16UC1, cv::Scalar(1500)));
  cv::imwrite(depth_left + frameName(14, ".png"), cv::Mat(480, 848, CV_8UC1, cv::Scalar(7)));
  fs::resize_file(depth_right + frameName(16, ".png"), 2000);
  // Timestamps: cam_right stalls at frame 8 (frame 7's time again), cam_left is 0.1 s late at 10.
  std::string t_right_7;
  editCsv(rec + "/frames.csv", [&](long i, std::string line) {
    std::vector<std::string> f = splitCsv(line);
    if (i == 8) t_right_7 = f[3];
    if (i == 9) f[3] = t_right_7;
    if (i == 11) f[2] = std::to_string(std::stod(f[2]) + 0.1);
    return joinCsv(f);
  });
  // OpenPose (cam_right sees the person in these frames): truncated, wrong length, NaN, inf.
  {
    const std::string path = openPose(rec, "cam_right", 18);
    const std::string text = sepmon::test::readText(path);
    std::ofstream(path) << text.substr(0, text.size() / 2);
  }
  {
    json j = readJson(openPose(rec, "cam_right", 20));
    j["people"][0]["pose_keypoints_2d"] = json::array({100.0, 200.0, 0.9, 110.0});
    writeJson(openPose(rec, "cam_right", 20), j);
  }
  for (const auto& [frame, token] : {std::pair<long, std::string>{22, "NaN"}, {24, "1e999"}}) {
    const std::string path = openPose(rec, "cam_right", frame);
    std::string text = sepmon::test::readText(path);
    const auto at = text.find("\"pose_keypoints_2d\":[") + 21;
    text.replace(at, text.find(',', at) - at, token);
    std::ofstream(path) << text;
  }
  // A corrupt OpenPose file whose bytes the parser's message quotes: not UTF-8, so the record
  // must still be written (it once ended the run with a JSON type_error).
  std::ofstream(openPose(rec, "cam_right", 34)) << "{\"people\": [\xbc\xff\xfe]}";
  // Joint states (one sample per frame: row i + 1 is frame i): nan, inf, out of range, missing.
  editCsv(rec + "/robot/joint_states.csv", [&](long i, std::string line) {
    std::vector<std::string> f = splitCsv(line);
    if (i == 27) f[1] = "nan";  // shoulder_pan_joint of frame 26
    if (i == 29) f[5] = "inf";  // wrist_2_joint of frame 28
    if (i == 31) f[3] = "4.0";  // elbow_joint of frame 30, limits ±π
    if (i == 33 || i == 34) return std::string("\x7f");
    return joinCsv(f);
  });

  const std::vector<FrameRecord> records = monitor(rec, "faulty");
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));  // nothing lost, no crash
  long faulty_frames = 0;
  for (const FrameRecord& r : records) {
    const auto it = expected.find(r.frame);
    if (it == expected.end()) continue;
    ++faulty_frames;
    const std::string fault = detectedFault(r, it->second);
    EXPECT_FALSE(fault.empty()) << "frame " << r.frame << ": no fault with '" << it->second
                                << "'; reason: " << r.reason;
    EXPECT_FALSE(permitsMotion(r.verdict)) << "frame " << r.frame << ": " << toString(r.verdict);
    EXPECT_TRUE(r.verdict == Verdict::kUnknown || r.verdict == Verdict::kUnsafe);
    EXPECT_FALSE(r.evidence_complete) << "frame " << r.frame;
    // An UNKNOWN verdict's reason names the fault itself.
    if (r.verdict == Verdict::kUnknown && !fault.empty()) {
      EXPECT_NE(r.reason.find(fault), std::string::npos) << "frame " << r.frame << ": " << r.reason;
    }
    // The same frame was SAFE or WARNING without the fault.
    EXPECT_TRUE(permitsMotion((*baseline_)[static_cast<std::size_t>(r.frame)].verdict))
        << "frame " << r.frame << " is not a frame the fault took SAFE away from";
  }
  EXPECT_EQ(faulty_frames, static_cast<long>(expected.size()));
  // Each fault stays in its own frame: the frames between are as SAFE as before, except the
  // one after a robot fault (no earlier joint state to take the robot's speed from).
  for (const FrameRecord& r : records) {
    if (r.frame < 4 || expected.count(r.frame) || expected.count(r.frame - 1)) continue;
    EXPECT_TRUE(r.faults.empty()) << "frame " << r.frame << ": " << r.faults[0];
  }
  // The summary counts every faulty frame.
  const json s = summary("faulty");
  EXPECT_EQ(s["frames"].get<long>(), kFrames);
  EXPECT_FALSE(s["interrupted"].get<bool>());
  long with_faults = 0;
  for (const FrameRecord& r : records) with_faults += r.faults.empty() ? 0 : 1;
  EXPECT_EQ(s["faulty"].get<long>(), with_faults);
  EXPECT_GE(s["faulty"].get<long>(), faulty_frames + 3);  // + the warm-up frames 0..2
  EXPECT_GE(s["verdicts"]["UNKNOWN"].get<long>() + s["verdicts"]["UNSAFE"].get<long>(),
            faulty_frames);
}

// The person is only in cam_right's detections in these frames (cam_left cannot see them yet).
constexpr long kLeaveFirst = 10, kLeaveLast = 15;

TEST_F(FaultsCliTest, APersonWhoLeavesIsNeverSafeAndIsFoundAgainOnReturn) {
  const std::string rec = copyOf(*dir_ + "/approach", "leave");
  for (long f = kLeaveFirst; f <= kLeaveLast; ++f) {
    for (const std::string& path : {openPose(rec, "cam_left", f), openPose(rec, "cam_right", f),
                                    rec + "/keypoints3d/" + frameName(f, "_keypoints.json")}) {
      json j = readJson(path);
      j["people"] = json::array();
      writeJson(path, j);
    }
  }
  const std::vector<FrameRecord> records = monitor(rec, "leave");
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));
  for (const FrameRecord& r : records) {
    const FrameRecord& before = (*baseline_)[static_cast<std::size_t>(r.frame)];
    if (r.frame >= kLeaveFirst && r.frame <= kLeaveLast) {
      ASSERT_TRUE(permitsMotion(before.verdict)) << "frame " << r.frame;
      EXPECT_FALSE(detectedFault(r, "no person observed").empty()) << "frame " << r.frame;
      EXPECT_FALSE(permitsMotion(r.verdict)) << "frame " << r.frame << ": " << r.reason;
      EXPECT_EQ(r.keypoints_valid, 0);
    } else if (r.frame > kLeaveLast) {
      // Back: found again at once (the tracker keeps the track for 15 missed frames).
      EXPECT_TRUE(detectedFault(r, "no person observed").empty()) << "frame " << r.frame;
      EXPECT_EQ(r.keypoints_valid, before.keypoints_valid) << "frame " << r.frame;
    }
  }
}

// A second "person": cam_right's person mirrored in cam_left's image (lifted with cam_left's
// depth: somewhere else in the cell), listed first, from frame 4 on.
void addSecondPerson(long first_frame,
                     const std::function<std::string(const std::string&, long)>& path) {
  for (long f = first_frame; f < kFrames; ++f) {
    const json right = readJson(path("cam_right", f));
    if (right["people"].empty()) continue;
    json other = right["people"][0];
    json& kp = other["pose_keypoints_2d"];
    for (std::size_t k = 0; k + 2 < kp.size(); k += 3)
      if (kp[k + 2].get<double>() > 0) kp[k] = 847.0 - kp[k].get<double>();
    json left = readJson(path("cam_left", f));
    left["people"].insert(left["people"].begin(), other);
    writeJson(path("cam_left", f), left);
  }
}

TEST_F(FaultsCliTest, ASecondPersonDoesNotReplaceThePersonOfInterest) {
  const std::string rec = copyOf(*dir_ + "/approach", "two_people");
  addSecondPerson(4, [&](const std::string& cam, long f) { return openPose(rec, cam, f); });
  const std::vector<FrameRecord> records = monitor(rec, "two_people");
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));
  for (const FrameRecord& r : records) {
    if (r.frame < 5) continue;
    const FrameRecord& before = (*baseline_)[static_cast<std::size_t>(r.frame)];
    // The tracked person stays the chosen one: the same keypoints, hence the same distance
    // (same seed and inputs: bit for bit), for the reason of continuity.
    EXPECT_NE(r.person_reason.find("continuity"), std::string::npos)
        << "frame " << r.frame << ": " << r.person_reason;
    EXPECT_EQ(r.keypoints_valid, before.keypoints_valid) << "frame " << r.frame;
    ASSERT_EQ(r.has_distance, before.has_distance) << "frame " << r.frame;
    if (r.has_distance) {
      EXPECT_EQ(r.d, before.d) << "frame " << r.frame;
    }
    EXPECT_EQ(r.verdict, before.verdict) << "frame " << r.frame << ": " << r.reason;
  }
}

TEST_F(FaultsCliTest, ThePersonOfInterestMissingBesideAnotherPersonIsNeverSafe) {
  const std::string rec = copyOf(*dir_ + "/approach", "swap");
  addSecondPerson(4, [&](const std::string& cam, long f) { return openPose(rec, cam, f); });
  for (long f = kLeaveFirst; f <= kLeaveLast; ++f) {
    const std::string path = openPose(rec, "cam_right", f);
    json j = readJson(path);
    j["people"] = json::array();
    writeJson(path, j);
  }
  const std::vector<FrameRecord> records = monitor(rec, "swap");
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));
  for (const FrameRecord& r : records) {
    if (r.frame < kLeaveFirst || r.frame > kLeaveLast) continue;
    EXPECT_FALSE(permitsMotion(r.verdict)) << "frame " << r.frame << ": " << toString(r.verdict)
                                           << " (" << r.reason << "), chosen: " << r.person_reason;
  }
}

TEST_F(FaultsCliTest, KeypointsHiddenByTheRobotNearItAreNeverSafe) {
  // work_beside: the person stands beside the robot, the right arm towards it. From frame 10 to
  // 14 the right elbow and wrist are hidden (0,0,0, as OpenPose reports keypoints that the robot
  // occludes) in both cameras: the forearm's segments are missing within λ of the robot.
  const std::string rec = *dir_ + "/beside";
  if (!fs::exists(rec)) {
    sepmon::sim::Simulator beside(
        sepmon::sim::loadScenario(SEPMON_SOURCE_DIR "/data/scenarios/work_beside.yaml"));
    beside.run(rec, 16, true);
  }
  const std::vector<FrameRecord> before = monitor(rec, "beside_baseline");
  const std::string hidden = copyOf(rec, "beside_hidden");
  for (long f = 10; f <= 14; ++f) {
    for (const char* cam : {"cam_left", "cam_right"}) {
      json j = readJson(openPose(hidden, cam, f));
      for (json& p : j["people"]) {
        json& kp = p["pose_keypoints_2d"];
        if (kp.size() != 75) continue;
        for (int k : {3, 4})  // BODY_25 RElbow, RWrist
          for (int c = 0; c < 3; ++c) kp[3 * k + c] = 0.0;
      }
      writeJson(openPose(hidden, cam, f), j);
    }
    const std::string path3d = hidden + "/keypoints3d/" + frameName(f, "_keypoints.json");
    json j = readJson(path3d);
    for (json& p : j["people"]) {
      json& kp = p["pose_keypoints_3d"];
      if (kp.size() != 100) continue;
      for (int k : {3, 4})
        for (int c = 0; c < 4; ++c) kp[4 * k + c] = 0.0;
    }
    writeJson(path3d, j);
  }
  const std::vector<FrameRecord> after = monitor(hidden, "beside_hidden");
  ASSERT_EQ(after.size(), before.size());
  // The segments that lose a keypoint: right_upper_arm (2-3), right_forearm and right_hand (3-4).
  const auto armMissing = [](const FrameRecord& r) {
    for (const char* s :
         {"segment 'right_upper_arm'", "segment 'right_forearm'", "segment 'right_hand'"})
      if (!detectedFault(r, s).empty()) return true;
    return false;
  };
  for (long f = 10; f <= 14; ++f) {
    const FrameRecord& r = after[static_cast<std::size_t>(f)];
    EXPECT_FALSE(armMissing(before[static_cast<std::size_t>(f)])) << "frame " << f;
    EXPECT_TRUE(armMissing(r)) << "frame " << f << ": " << r.reason;
    EXPECT_FALSE(permitsMotion(r.verdict)) << "frame " << f << ": " << r.reason;
    EXPECT_LT(r.keypoints_valid, before[static_cast<std::size_t>(f)].keypoints_valid);
  }
}

// Starts `sepmon monitor` in the background; returns its pid.
pid_t startMonitor(const std::string& args, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string cmd = std::string("exec ") + SEPMON_EXE + " " + args + " > " + log + " 2>&1";
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

long linesIn(const std::string& path) {
  std::ifstream in(path);
  long n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

class InterruptTest : public FaultsCliTest, public ::testing::WithParamInterface<int> {};

TEST_P(InterruptTest, LeavesACompleteResultsFileAndASummary) {
  const int signal_number = GetParam();
  const std::string out = *dir_ + "/interrupted_" + std::to_string(signal_number) + ".jsonl";
  // Many trials make each frame slow enough (≈ 0.1 s and more) to interrupt mid-run.
  const pid_t pid = startMonitor(
      "monitor " + *dir_ + "/approach --trials 1000000 --quiet --out " + out, out + ".log");
  ASSERT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(600);
  while (linesIn(out) < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(::kill(pid, signal_number), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << sepmon::test::readText(out + ".log");
  EXPECT_EQ(WEXITSTATUS(status), 0) << sepmon::test::readText(out + ".log");
  // Every line is a complete record, frames 0..n-1 in order, the file ends with a newline.
  const std::string text = sepmon::test::readText(out);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const std::vector<FrameRecord> records = sepmon::monitor::readFrameRecords(out);
  ASSERT_GE(records.size(), 3u);
  EXPECT_LT(records.size(), static_cast<std::size_t>(kFrames)) << "the run was not interrupted";
  for (std::size_t i = 0; i < records.size(); ++i)
    EXPECT_EQ(records[i].frame, static_cast<long>(i));
  const json s = readJson(out + ".summary.json");
  EXPECT_TRUE(s["interrupted"].get<bool>());
  EXPECT_EQ(s["frames"].get<long>(), static_cast<long>(records.size()));
  EXPECT_EQ(s["processed"].get<long>(), static_cast<long>(records.size()));
}

INSTANTIATE_TEST_SUITE_P(Signals, InterruptTest, ::testing::Values(SIGINT, SIGTERM));

}  // namespace

namespace {

TEST_F(FaultsCliTest, FallingBehindRealTimeMakesFramesUnknownAndDropsFrames) {
  // 10^6 trials per frame take far longer than the 33 ms frame period and the 50 ms latency
  // budget: every processed frame is late, and the frames that arrive meanwhile are dropped.
  const std::string out = *dir_ + "/realtime.jsonl";
  ASSERT_EQ(
      sepmon::test::runSepmon("monitor " + *dir_ + "/approach --realtime --trials 1000000 " +
                                  "--quiet --config " + *dir_ + "/fast_warmup.yaml --out " + out,
                              *dir_ + "/realtime.txt"),
      0)
      << sepmon::test::readText(*dir_ + "/realtime.txt");
  const std::vector<FrameRecord> records = sepmon::monitor::readFrameRecords(out);
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames));  // a dropped frame has a record
  long dropped = 0, late = 0;
  for (const FrameRecord& r : records) {
    const bool was_dropped = !detectedFault(r, "dropped: ").empty();
    const bool was_late = !detectedFault(r, "late: ").empty();
    dropped += was_dropped;
    late += was_late;
    EXPECT_TRUE(was_dropped || was_late || r.latency_ms <= 50.0) << "frame " << r.frame;
    if (was_dropped || was_late) {
      EXPECT_FALSE(permitsMotion(r.verdict)) << "frame " << r.frame;
    }
  }
  EXPECT_GT(dropped, 0);
  EXPECT_GT(late, 0);
  const json s = summary("realtime");
  EXPECT_EQ(s["dropped"].get<long>(), dropped);
  EXPECT_EQ(s["frames"].get<long>(), kFrames);
}

}  // namespace
