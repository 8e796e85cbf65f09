// `sepmon propagate MODEL.yaml`: propagation of distributions by the Monte Carlo method of
// JCGM 101:2008 for a model written as muParser expressions, with the GUM uncertainty framework
// (law of propagation, GUM 5.1.2 / 5.2.2) and its validation by MCM (§8) beside it.
// File format and output schema: docs/propagate.md and docs/formats.md.
#include <tbb/task_arena.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "sepmon/common/error.hpp"
#include "sepmon/uncertainty/adaptive_monte_carlo.hpp"
#include "sepmon/uncertainty/expression_model.hpp"
#include "sepmon/uncertainty/law_of_propagation.hpp"
#include "sepmon/uncertainty/monte_carlo.hpp"
#include "sepmon/uncertainty/sample_statistics.hpp"

namespace sepmon::app {
namespace {

namespace unc = sepmon::uncertainty;
using nlohmann::json;

struct PropagateArgs {
  std::string model_file;
  std::uint64_t trials = 1000000;
  bool adaptive = false;
  int ndig = 2;
  std::uint64_t seed = 1;
  bool json = false;
  int threads = 0;
};

// ---------------------------------------------------------------------------------------------
// Model file → plain structs (all validation here; every error names the file and the key).

struct ModelFile {
  std::string path;
  std::string name;
  unc::InputModel inputs;
  std::vector<unc::ExpressionModel::Output> outputs;
  double coverage = 0.95;
  std::vector<std::optional<double>> lambda;  // per output
};

struct DistributionSpec {
  std::vector<std::string> names;  // first is the canonical one
  std::vector<std::string> params;
  unc::Distribution (*make)(const std::vector<double>&);
};

const std::vector<DistributionSpec>& distributionSpecs() {
  using unc::Distribution;
  static const std::vector<DistributionSpec> specs = {
      {{"normal", "gaussian"},
       {"mean", "sd"},
       [](const std::vector<double>& p) { return Distribution::gaussian(p[0], p[1]); }},
      {{"uniform", "rectangular"},
       {"low", "high"},
       [](const std::vector<double>& p) { return Distribution::rectangular(p[0], p[1]); }},
      {{"triangular"},
       {"low", "mode", "high"},
       [](const std::vector<double>& p) { return Distribution::triangular(p[0], p[1], p[2]); }},
      {{"trapezoidal"},
       {"low", "high", "beta"},
       [](const std::vector<double>& p) { return Distribution::trapezoidal(p[0], p[1], p[2]); }},
      {{"ctrap"},
       {"low", "high", "d"},
       [](const std::vector<double>& p) {
         return Distribution::curvilinearTrapezoid(p[0], p[1], p[2]);
       }},
      {{"arcsine"},
       {"low", "high"},
       [](const std::vector<double>& p) { return Distribution::arcSine(p[0], p[1]); }},
      {{"t"},
       {"mean", "scale", "dof"},
       [](const std::vector<double>& p) { return Distribution::studentT(p[0], p[1], p[2]); }},
      {{"exponential"},
       {"mean"},
       [](const std::vector<double>& p) { return Distribution::exponential(p[0]); }},
      {{"gamma"},
       {"shape", "scale"},
       [](const std::vector<double>& p) { return Distribution::gamma(p[0], p[1]); }},
  };
  return specs;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

class ModelFileReader {
 public:
  explicit ModelFileReader(std::string path) : path_(std::move(path)) {}

  ModelFile read() {
    YAML::Node root;
    try {
      root = YAML::LoadFile(path_);
    } catch (const YAML::BadFile&) {
      throw InputError("cannot open the model file", path_);
    } catch (const YAML::ParserException& e) {
      throw InputError("malformed YAML at line " + std::to_string(e.mark.line + 1) + ", column " +
                           std::to_string(e.mark.column + 1) + ": " + e.msg,
                       path_);
    }
    if (!root.IsMap()) throw InputError("the model file must be a YAML mapping", path_);
    const std::set<std::string> known = {"name",        "description", "model", "inputs",
                                         "correlation", "coverage",    "lambda"};
    for (const auto& entry : root) {
      const std::string key = scalar(entry.first, "(top level)");
      if (!known.count(key)) {
        fail(
            "unknown key (expected one of: name, description, model, inputs, correlation, "
            "coverage, lambda)",
            key);
      }
    }
    ModelFile file;
    file.path = path_;
    if (root["name"]) file.name = scalar(root["name"], "name");
    readOutputs(root["model"], file);
    readInputs(root["inputs"], root["correlation"], file);
    if (root["coverage"]) {
      file.coverage = number(root["coverage"], "coverage");
      if (!(file.coverage > 0.0 && file.coverage < 1.0)) {
        fail("coverage probability must be in (0, 1)", "coverage");
      }
    }
    readLambda(root["lambda"], file);
    return file;
  }

 private:
  [[noreturn]] void fail(const std::string& message, const std::string& field) const {
    throw InputError(message, path_, -1, field);
  }

  std::string scalar(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) fail("expected a scalar value", field);
    return node.Scalar();
  }

  double number(const YAML::Node& node, const std::string& field) const {
    if (!node || node.IsNull()) fail("missing value", field);
    if (!node.IsScalar()) fail("expected a number", field);
    try {
      return node.as<double>();
    } catch (const YAML::Exception&) {
      fail("expected a number, got '" + node.Scalar() + "'", field);
    }
  }

  void readOutputs(const YAML::Node& model, ModelFile& file) const {
    if (!model)
      fail("missing: give an expression, or a mapping of output names to expressions", "model");
    if (model.IsScalar()) {
      file.outputs.push_back({"Y", model.Scalar()});
    } else if (model.IsMap()) {
      for (const auto& entry : model) {
        const std::string name = scalar(entry.first, "model");
        file.outputs.push_back({name, scalar(entry.second, "model." + name)});
      }
    } else {
      fail("expected an expression or a mapping of output names to expressions", "model");
    }
    if (file.outputs.empty()) fail("no output expression", "model");
  }

  unc::Distribution readTerm(const YAML::Node& node, const std::string& field) const {
    if (!node.IsMap()) fail("expected a PDF such as {dist: normal, mean: 0, sd: 1}", field);
    if (!node["dist"]) fail("missing key 'dist' (the distribution)", field + ".dist");
    const std::string dist = scalar(node["dist"], field + ".dist");
    const DistributionSpec* spec = nullptr;
    std::vector<std::string> known;
    for (const DistributionSpec& s : distributionSpecs()) {
      known.push_back(s.names[0]);
      for (const std::string& n : s.names) {
        if (n == dist) spec = &s;
      }
    }
    if (!spec)
      fail("unknown distribution '" + dist + "' (known: " + join(known) + ")", field + ".dist");
    for (const auto& entry : node) {
      const std::string key = scalar(entry.first, field);
      if (key == "dist") continue;
      if (std::find(spec->params.begin(), spec->params.end(), key) == spec->params.end()) {
        fail("unknown parameter '" + key + "' of a " + spec->names[0] +
                 " distribution (expected: " + join(spec->params) + ")",
             field + "." + key);
      }
    }
    std::vector<double> values;
    for (const std::string& param : spec->params) {
      if (!node[param]) {
        fail("missing parameter '" + param + "' of a " + spec->names[0] + " distribution (" +
                 join(spec->params) + ")",
             field + "." + param);
      }
      values.push_back(number(node[param], field + "." + param));
    }
    try {
      return spec->make(values);
    } catch (const std::invalid_argument& e) {
      fail(e.what(), field);
    }
  }

  // One input: a PDF, a sequence of PDF terms, or {sum: [terms]}.
  std::vector<unc::Distribution> readInput(const YAML::Node& node, const std::string& field) const {
    YAML::Node terms = node;
    std::string terms_field = field;
    if (node.IsMap() && node["sum"]) {
      if (node.size() != 1) fail("a sum input holds only the key 'sum'", field);
      terms = node["sum"];
      terms_field = field + ".sum";
    }
    std::vector<unc::Distribution> out;
    if (terms.IsSequence()) {
      if (terms.size() == 0) fail("empty sum of PDF terms", terms_field);
      for (std::size_t t = 0; t < terms.size(); ++t) {
        out.push_back(readTerm(terms[t], terms_field + "[" + std::to_string(t) + "]"));
      }
    } else {
      out.push_back(readTerm(terms, terms_field));
    }
    return out;
  }

  struct Correlation {
    std::string a, b;
    double r;
    std::string field;
  };

  std::vector<Correlation> readCorrelation(const YAML::Node& node,
                                           const std::vector<std::string>& names) const {
    std::vector<Correlation> pairs;
    if (!node) return pairs;
    auto check_name = [&](const std::string& name, const std::string& field) {
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        fail("unknown input '" + name + "'", field);
      }
    };
    if (node.IsSequence()) {  // [[a, b, r], …]
      for (std::size_t i = 0; i < node.size(); ++i) {
        const std::string field = "correlation[" + std::to_string(i) + "]";
        const YAML::Node& t = node[i];
        if (!t.IsSequence() || t.size() != 3) fail("expected [input, input, r]", field);
        Correlation c{scalar(t[0], field), scalar(t[1], field), number(t[2], field), field};
        check_name(c.a, field);
        check_name(c.b, field);
        if (c.a == c.b) fail("an input's correlation with itself is 1", field);
        pairs.push_back(c);
      }
    } else if (node.IsMap()) {  // {inputs: [...], matrix: [[...]]}
      if (!node["inputs"] || !node["inputs"].IsSequence()) {
        fail("expected a list of input names", "correlation.inputs");
      }
      if (!node["matrix"] || !node["matrix"].IsSequence()) {
        fail("expected a square matrix (list of rows)", "correlation.matrix");
      }
      std::vector<std::string> members;
      for (std::size_t i = 0; i < node["inputs"].size(); ++i) {
        members.push_back(scalar(node["inputs"][i], "correlation.inputs"));
        check_name(members.back(), "correlation.inputs");
      }
      const YAML::Node& m = node["matrix"];
      if (m.size() != members.size()) fail("needs one row per input", "correlation.matrix");
      for (std::size_t i = 0; i < members.size(); ++i) {
        const std::string row = "correlation.matrix[" + std::to_string(i) + "]";
        if (!m[i].IsSequence() || m[i].size() != members.size()) {
          fail("needs one value per input", row);
        }
        for (std::size_t j = 0; j < members.size(); ++j) {
          const double r = number(m[i][j], row);
          if (i == j && r != 1.0) fail("the diagonal must be 1", row);
          if (j > i) pairs.push_back({members[i], members[j], r, row});
          if (j < i && r != number(m[j][i], row)) fail("the matrix must be symmetric", row);
        }
      }
    } else {
      fail("expected a list of [input, input, r] or {inputs, matrix}", "correlation");
    }
    for (const Correlation& c : pairs) {
      if (!(std::fabs(c.r) <= 1.0)) fail("a correlation coefficient must be in [-1, 1]", c.field);
    }
    return pairs;
  }

  void readInputs(const YAML::Node& node, const YAML::Node& correlation, ModelFile& file) const {
    if (!node) fail("missing: a mapping of input names to PDFs", "inputs");
    if (!node.IsMap() || node.size() == 0) {
      fail("expected a mapping of input names to PDFs", "inputs");
    }
    std::vector<std::string> names;
    std::vector<std::vector<unc::Distribution>> pdfs;
    for (const auto& entry : node) {
      names.push_back(scalar(entry.first, "inputs"));
      if (std::count(names.begin(), names.end(), names.back()) > 1) {
        fail("input defined twice", "inputs." + names.back());
      }
      pdfs.push_back(readInput(entry.second, "inputs." + names.back()));
    }
    const std::vector<Correlation> pairs = readCorrelation(correlation, names);

    // Correlated inputs form Gaussian groups (connected components of the correlation pairs).
    std::vector<std::size_t> group(names.size());
    std::iota(group.begin(), group.end(), 0);
    auto root = [&](std::size_t i) {
      while (group[i] != i) i = group[i];
      return i;
    };
    auto index = [&](const std::string& n) {
      return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
    };
    for (const Correlation& c : pairs) {
      for (const std::string& n : {c.a, c.b}) {
        const auto& terms = pdfs[index(n)];
        if (terms.size() != 1 || terms[0].kind() != unc::DistributionKind::kGaussian) {
          fail("input '" + n +
                   "' is not a single normal PDF: correlation is supported between normal inputs "
                   "(the multivariate Gaussian of JCGM 101 6.4.8)",
               c.field);
        }
      }
      group[root(index(c.a))] = root(index(c.b));
    }
    std::vector<bool> added(names.size(), false);
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (added[i]) continue;
      std::vector<std::size_t> members;
      for (std::size_t j = i; j < names.size(); ++j) {
        if (root(j) == root(i)) members.push_back(j);
      }
      if (members.size() == 1) {
        file.inputs.addSum(names[i], pdfs[i]);
        added[i] = true;
        continue;
      }
      const auto k = static_cast<Eigen::Index>(members.size());
      std::vector<std::string> group_names;
      unc::VecX mean(k), sd(k);
      unc::MatX r = unc::MatX::Identity(k, k);
      for (Eigen::Index a = 0; a < k; ++a) {
        const std::size_t m = members[static_cast<std::size_t>(a)];
        group_names.push_back(names[m]);
        mean[a] = pdfs[m][0].parameter(0);
        sd[a] = pdfs[m][0].parameter(1);
        added[m] = true;
      }
      for (const Correlation& c : pairs) {
        const auto a = std::find(group_names.begin(), group_names.end(), c.a);
        const auto b = std::find(group_names.begin(), group_names.end(), c.b);
        if (a == group_names.end() || b == group_names.end()) continue;
        r(a - group_names.begin(), b - group_names.begin()) = c.r;
        r(b - group_names.begin(), a - group_names.begin()) = c.r;
      }
      try {
        file.inputs.addGaussian(group_names, mean, sd, r);
      } catch (const std::invalid_argument& e) {
        fail(std::string(e.what()) + " (inputs " + join(group_names) + ")", "correlation");
      }
    }
  }

  void readLambda(const YAML::Node& node, ModelFile& file) const {
    file.lambda.assign(file.outputs.size(), std::nullopt);
    if (!node) return;
    if (node.IsScalar()) {
      const double lambda = number(node, "lambda");
      for (auto& l : file.lambda) l = lambda;
      return;
    }
    if (!node.IsMap()) fail("expected a number or a mapping of output names to numbers", "lambda");
    for (const auto& entry : node) {
      const std::string name = scalar(entry.first, "lambda");
      std::size_t k = 0;
      while (k < file.outputs.size() && file.outputs[k].name != name) ++k;
      if (k == file.outputs.size()) fail("unknown output '" + name + "'", "lambda." + name);
      file.lambda[k] = number(entry.second, "lambda." + name);
    }
  }

  std::string path_;
};

// ---------------------------------------------------------------------------------------------
// Results.

struct OutputResult {
  std::string name;
  unc::SampleSummary mcm;
  double guf_y = 0.0, guf_u = 0.0, guf_k = 0.0, guf_dof = 0.0;
  unc::CoverageInterval guf_interval;
  unc::GufValidation validation;
  bool has_second_order = false;
  double u2 = 0.0;
  unc::CoverageInterval interval2;
  unc::GufValidation validation2;
};

struct RunInfo {
  std::uint64_t trials = 0;
  std::optional<unc::AdaptiveResult> adaptive;
  bool inputs_gaussian = false;
  double elapsed_s = 0.0;
};

json toJson(const unc::CoverageInterval& c) { return json::array({c.low, c.high}); }

json toJson(const OutputResult& r, int ndig, bool inputs_gaussian) {
  json out;
  out["name"] = r.name;
  out["y"] = r.mcm.estimate;
  out["u"] = r.mcm.standard_uncertainty;
  out["coverage"] = {
      {"p", r.mcm.p}, {"symmetric", toJson(r.mcm.symmetric)}, {"shortest", toJson(r.mcm.shortest)}};
  out["lambda"] = r.mcm.lambda ? json(*r.mcm.lambda) : json(nullptr);
  out["p_at_most_lambda"] =
      r.mcm.probability_at_most_lambda ? json(*r.mcm.probability_at_most_lambda) : json(nullptr);
  json guf = {{"y", r.guf_y},
              {"u", r.guf_u},
              {"dof", std::isfinite(r.guf_dof) ? json(r.guf_dof) : json(nullptr)},
              {"k", r.guf_k},
              {"interval", toJson(r.guf_interval)},
              {"ndig", ndig},
              {"delta", r.validation.delta},
              {"d_low", r.validation.d_low},
              {"d_high", r.validation.d_high},
              {"validated", r.validation.validated}};
  if (r.has_second_order) {
    guf["second_order"] = {{"u", r.u2},
                           {"interval", toJson(r.interval2)},
                           {"delta", r.validation2.delta},
                           {"d_low", r.validation2.d_low},
                           {"d_high", r.validation2.d_high},
                           {"validated", r.validation2.validated},
                           {"inputs_gaussian", inputs_gaussian}};
  } else {
    guf["second_order"] = nullptr;
  }
  out["guf"] = guf;
  return out;
}

void printJson(const ModelFile& file, const PropagateArgs& args, const RunInfo& info,
               const std::vector<OutputResult>& results) {
  json root = toJson(results.front(), args.ndig, info.inputs_gaussian);
  root.erase("name");
  root["schema"] = "sepmon.propagate/1";
  root["model_file"] = file.path;
  root["name"] = file.name;
  root["method"] = "JCGM 101:2008 Monte Carlo method; GUF: GUM 5.1.2/5.2.2";
  root["seed"] = args.seed;
  root["trials"] = info.trials;
  if (info.adaptive) {
    json deltas = json::array();
    for (double d : info.adaptive->delta) deltas.push_back(d);
    root["adaptive"] = {{"ndig", args.ndig},
                        {"batch_size", info.adaptive->batch_size},
                        {"batches", info.adaptive->batches},
                        {"stabilized", info.adaptive->stabilized},
                        {"delta", deltas}};
  } else {
    root["adaptive"] = nullptr;
  }
  json outputs = json::array();
  for (const OutputResult& r : results)
    outputs.push_back(toJson(r, args.ndig, info.inputs_gaussian));
  root["outputs"] = outputs;
  json inputs = json::array();
  const unc::VecX x = file.inputs.expectation();
  const unc::MatX ux = file.inputs.gufCovariance();
  for (std::size_t i = 0; i < file.inputs.size(); ++i) {
    const auto e = static_cast<Eigen::Index>(i);
    inputs.push_back({{"name", file.inputs.names()[i]},
                      {"pdf", file.inputs.describe(i)},
                      {"estimate", x[e]},
                      {"u", std::sqrt(ux(e, e))}});
  }
  root["inputs"] = inputs;
  root["elapsed_s"] = info.elapsed_s;
  // The model file's names and description are printed as they are; bytes that are not UTF-8
  // become U+FFFD (an exception here was a runtime failure, exit 1; found by fuzzing).
  std::cout << root.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
}

// Decimals showing ndig + 2 significant digits of u.
int decimalsFor(double u, int ndig) {
  if (!(u > 0.0) || !std::isfinite(u)) return 6;
  return std::max(0, ndig + 1 - static_cast<int>(std::floor(std::log10(u))));
}

std::string fixed(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

std::string interval(const unc::CoverageInterval& c, int decimals) {
  return "[" + fixed(c.low, decimals) + ", " + fixed(c.high, decimals) + "]";
}

void printTable(const ModelFile& file, const PropagateArgs& args, const RunInfo& info,
                const std::vector<OutputResult>& results) {
  std::ostringstream out;
  const double p = results.front().mcm.p;
  out << "sepmon propagate " << file.path << (file.name.empty() ? "" : "  (" + file.name + ")")
      << "\n";
  out << "Monte Carlo method (JCGM 101:2008): M = " << info.trials << " trials, seed " << args.seed;
  if (info.adaptive) {
    out << ", adaptive (7.9): " << info.adaptive->batches << " batches of "
        << info.adaptive->batch_size << ", ndig = " << args.ndig
        << (info.adaptive->stabilized ? ", stabilized" : ", NOT stabilized (trial limit)");
  }
  out << "\n";
  char line[512];
  std::snprintf(line, sizeof line, "  %-12s %14s %14s   %-30s %-30s %s\n", "output", "y", "u(y)",
                (fixed(100 * p, 1) + " % symmetric").c_str(),
                (fixed(100 * p, 1) + " % shortest").c_str(), "P(Y <= lambda)");
  out << line;
  for (const OutputResult& r : results) {
    const int d = decimalsFor(r.mcm.standard_uncertainty, args.ndig);
    std::string lambda = "-";
    if (r.mcm.probability_at_most_lambda) {
      lambda =
          fixed(*r.mcm.probability_at_most_lambda, 6) + " (lambda " + fixed(*r.mcm.lambda, d) + ")";
    }
    std::snprintf(line, sizeof line, "  %-12s %14s %14s   %-30s %-30s %s\n", r.name.c_str(),
                  fixed(r.mcm.estimate, d).c_str(), fixed(r.mcm.standard_uncertainty, d).c_str(),
                  interval(r.mcm.symmetric, d).c_str(), interval(r.mcm.shortest, d).c_str(),
                  lambda.c_str());
    out << line;
  }
  out << "GUM uncertainty framework (law of propagation) and its validation by MCM (JCGM 101 8), "
         "ndig = "
      << args.ndig << ":\n";
  std::snprintf(line, sizeof line, "  %-12s %14s %14s %8s   %-30s %s\n", "output", "y", "u(y)", "k",
                "interval", "validation");
  out << line;
  for (const OutputResult& r : results) {
    const int d = decimalsFor(r.guf_u, args.ndig);
    auto verdict = [&](const unc::GufValidation& v) {
      return "d_low " + fixed(v.d_low, d + 1) + ", d_high " + fixed(v.d_high, d + 1) + ", delta " +
             fixed(v.delta, d + 1) + ": " + (v.validated ? "validated" : "NOT validated");
    };
    std::snprintf(line, sizeof line, "  %-12s %14s %14s %8s   %-30s %s\n", r.name.c_str(),
                  fixed(r.guf_y, d).c_str(), fixed(r.guf_u, d).c_str(), fixed(r.guf_k, 3).c_str(),
                  interval(r.guf_interval, d).c_str(), verdict(r.validation).c_str());
    out << line;
    if (r.has_second_order) {
      std::snprintf(line, sizeof line, "  %-12s %14s %14s %8s   %-30s %s\n", "  2nd order", "",
                    fixed(r.u2, d).c_str(), fixed(r.guf_k, 3).c_str(),
                    interval(r.interval2, d).c_str(), verdict(r.validation2).c_str());
      out << line;
    }
  }
  if (!results.empty() && results.front().has_second_order && !info.inputs_gaussian) {
    out << "  (2nd order: GUM 5.1.2 note terms, derived for normal inputs; some inputs are not)\n";
  }
  std::cout << out.str();
}

// ---------------------------------------------------------------------------------------------

int runPropagateHere(const PropagateArgs& args);

// --threads N bounds every parallel step (trials, sorting) by running them in an arena of N.
int runPropagate(const PropagateArgs& args) {
  if (args.threads <= 0) return runPropagateHere(args);
  tbb::task_arena arena(args.threads);
  return arena.execute([&] { return runPropagateHere(args); });
}

int runPropagateHere(const PropagateArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  ModelFile file = ModelFileReader(args.model_file).read();

  std::shared_ptr<const unc::ExpressionModel> model;
  try {
    model = std::make_shared<unc::ExpressionModel>(file.inputs.names(), file.outputs);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what(), file.path, -1, "model");
  }
  unc::MonteCarloOptions mc_options;
  mc_options.seed = args.seed;  // threads: the arena of runPropagate
  unc::MonteCarlo mc(file.inputs, model, mc_options);

  // Per output: all sample values, ascending.
  std::vector<std::vector<double>> sorted(file.outputs.size());
  RunInfo info;
  if (args.adaptive) {
    unc::AdaptiveOptions options;
    options.ndig = args.ndig;
    options.p = file.coverage;
    try {
      info.adaptive = unc::runAdaptive(mc, options);
    } catch (const std::invalid_argument& e) {  // a batch summary met NaN or inf model values
      throw InputError(std::string(e.what()) + ": the model is undefined for some input values",
                       file.path, -1, "model");
    }
    info.trials = info.adaptive->trials;
    sorted = std::move(info.adaptive->sorted_samples);
  } else {
    if (args.trials < 2) throw InputError("needs at least 2 trials", "", -1, "--trials");
    const unc::MatX samples = mc.run(args.trials);
    info.trials = args.trials;
    for (std::size_t k = 0; k < sorted.size(); ++k) {
      const auto col = samples.col(static_cast<Eigen::Index>(k));
      sorted[k].assign(col.data(), col.data() + col.size());
    }
  }

  for (std::size_t k = 0; k < sorted.size(); ++k) {
    std::size_t bad = 0;
    for (double v : sorted[k]) bad += std::isfinite(v) ? 0 : 1;
    if (bad > 0) {
      throw InputError("output '" + file.outputs[k].name + "' is not finite in " +
                           std::to_string(bad) + " of " + std::to_string(sorted[k].size()) +
                           " trials: the model is undefined for some input values",
                       file.path, -1, "model");
    }
  }

  unc::LpuOptions lpu_options;
  lpu_options.p = file.coverage;
  const unc::LpuResult lpu = unc::lawOfPropagation(*model, file.inputs, lpu_options);
  info.inputs_gaussian = true;
  for (std::size_t i = 0; i < file.inputs.size(); ++i) {
    info.inputs_gaussian = info.inputs_gaussian && file.inputs.isGaussian(i);
  }

  std::vector<OutputResult> results;
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    const auto e = static_cast<Eigen::Index>(k);
    OutputResult r;
    r.name = file.outputs[k].name;
    unc::SummaryOptions summary_options;
    summary_options.p = file.coverage;
    summary_options.lambda = file.lambda[k];
    Eigen::Map<unc::VecX> view(sorted[k].data(), static_cast<Eigen::Index>(sorted[k].size()));
    // Already sorted by the adaptive procedure; sorting again is cheap and keeps one path.
    r.mcm = unc::summarizeSamples(view, summary_options, true);
    r.guf_y = lpu.y[e];
    r.guf_u = lpu.u[e];
    r.guf_k = lpu.coverage_factor[e];
    r.guf_dof = lpu.dof[e];
    r.guf_interval = lpu.intervals[k];
    r.validation = unc::validateGuf(r.guf_interval, r.guf_u, r.mcm.symmetric, args.ndig);
    if (lpu.has_second_order) {
      r.has_second_order = true;
      r.u2 = lpu.u_second_order[e];
      r.interval2 = lpu.intervals_second_order[k];
      r.validation2 = unc::validateGuf(r.interval2, r.u2, r.mcm.symmetric, args.ndig);
    }
    results.push_back(r);
  }
  info.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (args.json) {
    printJson(file, args, info, results);
  } else {
    printTable(file, args, info, results);
  }
  return 0;
}

std::function<int()> setupPropagate(CLI::App& sub) {
  auto args = std::make_shared<PropagateArgs>();
  sub.add_option("model", args->model_file,
                 "model file (YAML): model, inputs, correlation, coverage")
      ->required();
  auto* trials = sub.add_option("--trials", args->trials, "number of Monte Carlo trials M")
                     ->capture_default_str();
  auto* adaptive =
      sub.add_flag("--adaptive", args->adaptive,
                   "adaptive Monte Carlo procedure (JCGM 101 7.9) instead of --trials");
  trials->excludes(adaptive);
  sub.add_option(
         "--ndig", args->ndig,
         "significant digits of u(y): --adaptive stopping rule and GUF validation tolerance")
      ->check(CLI::Range(1, 6))
      ->capture_default_str();
  sub.add_option("--seed", args->seed, "random seed (same seed, same result on any thread count)")
      ->capture_default_str();
  sub.add_flag("--json", args->json, "print the results as one JSON object");
  sub.add_option("--threads", args->threads, "worker threads (0: all cores)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  return [args] { return runPropagate(*args); };
}

const Registration registration{
    {"propagate", "propagate uncertainty through a model file (GUM Supplement 1 Monte Carlo)",
     setupPropagate}};

}  // namespace
}  // namespace sepmon::app
