// `sepmon validate REC RESULTS.jsonl [REC RESULTS.jsonl ...] [--json | --markdown]`: monitor runs
// against their recordings' ground truth — coverage, discrepancy, missed dangers, false alarms —
// per run and pooled (docs/validation.md).
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "command.hpp"
#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/io/recording.hpp"
#include "sepmon/monitor/validation.hpp"

namespace sepmon::app {
namespace {

struct ValidateArgs {
  std::vector<std::string> pairs;  // REC RESULTS [REC RESULTS ...]
  bool json = false;
  bool markdown = false;
  std::string per_frame;  // CSV of every compared frame, all runs
};

void writePerFrameCsv(const std::string& path, const std::vector<monitor::ValidationResult>& runs) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << "scenario,speed,frame,verdict,evidence_complete,d,u_d,lo,hi,d_true,d_true_exact,"
         "lambda,covered\n";
  out << std::setprecision(9);
  for (const monitor::ValidationResult& r : runs)
    for (const monitor::ValidationFrame& f : r.frames) {
      out << r.scenario << "," << r.speed << "," << f.frame << "," << toString(f.verdict) << ","
          << (f.evidence_complete ? 1 : 0) << ",";
      if (f.has_interval)
        out << f.d << "," << f.u_d << "," << f.lo << "," << f.hi << ",";
      else
        out << ",,,,";
      out << f.d_true << "," << f.d_true_exact << "," << f.lambda << "," << (f.covered() ? 1 : 0)
          << "\n";
    }
  if (!out) throw std::runtime_error(path + ": write failed");
}

nlohmann::json toJson(const monitor::ValidationStats& s) {
  nlohmann::json j;
  j["frames"] = s.frames;
  j["frames_with_interval"] = s.with_interval;
  j["frames_with_evidence"] = s.with_evidence;
  j["coverage"] = s.coverage;
  j["coverage_all_intervals"] = s.coverage_all;
  j["coverage_band_3sigma"] = s.coverage_band;
  j["discrepancy"] = s.discrepancy;
  j["q95_normalised_error"] = s.q95_normalised;
  j["coverage_ci95"] = {s.coverage_ci[0], s.coverage_ci[1]};
  j["q95_normalised_error_ci95"] = {s.q95_normalised_ci[0], s.q95_normalised_ci[1]};
  j["discrepancy_ci95"] = {s.discrepancy_ci[0], s.discrepancy_ci[1]};
  j["bootstrap_block_frames"] = s.bootstrap_block;
  j["mean_expanded_uncertainty"] = s.mean_expanded;
  j["q95_error"] = s.q95_error;
  j["missed_dangers"] = s.missed_dangers;
  j["false_alarms"] = s.false_alarms;
  j["unknown"] = s.unknown;
  j["true_dangers"] = s.true_dangers;
  return j;
}

// The discrepancy's bootstrap interval for the text output.
std::string discrepancyInterval(const monitor::ValidationStats& s) {
  if (s.bootstrap_block == 0) return "too few claims for an interval";
  std::ostringstream os;
  os << std::setprecision(3) << "95 % bootstrap interval " << 100 * s.discrepancy_ci[0] << "-"
     << 100 * s.discrepancy_ci[1] << " %";
  return os.str();
}

void printText(const monitor::ValidationResult& r) {
  const monitor::ValidationStats& s = r.stats;
  std::cout << std::setprecision(4) << "scenario " << r.scenario << ", speed " << r.speed << "\n"
            << "frames " << s.frames << " (" << s.with_interval << " with an interval, "
            << s.with_evidence << " of them with complete evidence, " << s.unknown << " UNKNOWN)\n"
            << "coverage of the 95 % interval: " << 100 * s.coverage << " % (±"
            << 100 * s.coverage_band << " % at 3 sigma; " << 100 * s.coverage_all
            << " % including UNKNOWN frames)\n"
            << "discrepancy: " << 100 * s.discrepancy << " % (" << discrepancyInterval(s)
            << "; q95 |d - d_true|/u = " << s.q95_normalised << ", 1.96 expected)\n"
            << "mean expanded uncertainty " << 1000 * s.mean_expanded << " mm, q95 |error| "
            << 1000 * s.q95_error << " mm\n"
            << "true dangers " << s.true_dangers << ", missed dangers " << s.missed_dangers
            << ", false alarms " << s.false_alarms << "\n";
}

void printMarkdownRow(const std::string& scenario, const std::string& speed,
                      const monitor::ValidationStats& s) {
  std::cout << std::fixed << "| " << scenario << " | " << speed << " | " << s.with_evidence << " / "
            << s.frames << " | " << std::setprecision(1) << 100 * s.coverage << " ± "
            << 100 * s.coverage_band << " | " << 100 * s.coverage_all << " | "
            << 100 * s.discrepancy << std::setprecision(0);
  if (s.bootstrap_block > 0) {
    std::cout << " [" << 100 * s.discrepancy_ci[0] << ", " << 100 * s.discrepancy_ci[1] << "]";
  } else {
    std::cout << " [—]";
  }
  std::cout << " | " << std::setprecision(2) << s.q95_normalised << " | " << std::setprecision(1)
            << 1000 * s.mean_expanded << " | " << 1000 * s.q95_error << " | " << s.true_dangers
            << " | " << s.missed_dangers << " | " << s.false_alarms << " |\n";
}

monitor::ValidationResult validatePair(const std::string& recording_dir,
                                       const std::string& results) {
  const io::Recording recording = io::Recording::open(recording_dir);
  const io::Rig& rig = recording.rig();
  geometry::RobotModel model = geometry::RobotModel::fromUrdfFile(
      rig.robot.urdf, geometry::PackagePath::fromEnvironment(rig.robot.package_path));
  model.setBasePose(rig.robot.T_world_base);
  return monitor::validateRun(recording, model, monitor::readFrameRecords(results));
}

int runValidate(const ValidateArgs& args) {
  if (args.pairs.size() % 2 != 0)
    throw std::invalid_argument("validate takes pairs of REC RESULTS; got an odd count");
  if (args.json && args.markdown)
    throw std::invalid_argument("--json and --markdown exclude each other");
  std::vector<monitor::ValidationResult> runs;
  std::vector<monitor::ValidationFrame> pooled;
  for (std::size_t i = 0; i < args.pairs.size(); i += 2) {
    runs.push_back(validatePair(args.pairs[i], args.pairs[i + 1]));
    pooled.insert(pooled.end(), runs.back().frames.begin(), runs.back().frames.end());
  }
  const monitor::ValidationStats all = monitor::computeValidationStats(pooled);
  if (!args.per_frame.empty()) writePerFrameCsv(args.per_frame, runs);
  if (args.json) {
    auto one = [](const monitor::ValidationResult& r) {
      nlohmann::json j = toJson(r.stats);
      j["schema"] = "sepmon.validation/1";
      j["scenario"] = r.scenario;
      j["speed"] = r.speed;
      return j;
    };
    if (runs.size() == 1) {
      std::cout << one(runs.front()).dump(2) << "\n";
      return 0;
    }
    nlohmann::json j;
    j["schema"] = "sepmon.validation_table/1";
    j["runs"] = nlohmann::json::array();
    for (const auto& r : runs) j["runs"].push_back(one(r));
    j["pooled"] = toJson(all);
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  if (args.markdown) {
    std::cout << "| scenario | speed | frames (with evidence / all) | coverage % (± 3σ) | "
                 "coverage incl. UNKNOWN % | discrepancy % [95 % CI] | q95 |e|/u | mean U mm | "
                 "q95 |e| mm | "
                 "true dangers | missed dangers | false alarms |\n"
                 "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : runs) printMarkdownRow(r.scenario, r.speed, r.stats);
    if (runs.size() > 1) printMarkdownRow("**all**", "", all);
    return 0;
  }
  for (const auto& r : runs) printText(r);
  if (runs.size() > 1) {
    monitor::ValidationResult total;
    total.scenario = "all";
    total.speed = "all";
    total.stats = all;
    printText(total);
  }
  return 0;
}

const Registration registration{{
    "validate",
    "Validate a monitor run against the recording's ground truth (coverage, discrepancy, "
    "missed dangers)",
    [](CLI::App& sub) {
      auto args = std::make_shared<ValidateArgs>();
      sub.add_option("pairs", args->pairs,
                     "REC RESULTS [REC RESULTS ...]: simulated recordings with groundtruth/ and "
                     "their monitor output (JSON Lines)")
          ->required()
          ->check(CLI::ExistingPath);
      sub.add_flag("--json", args->json,
                   "print JSON (sepmon.validation/1; sepmon.validation_table/1 for several runs)");
      sub.add_option("--per-frame", args->per_frame,
                     "also write every compared frame as CSV (docs/formats.md)");
      sub.add_flag("--markdown", args->markdown,
                   "print the table of docs/validation.md (one row per run, pooled last)");
      return [args] { return runValidate(*args); };
    },
}};

}  // namespace
}  // namespace sepmon::app
