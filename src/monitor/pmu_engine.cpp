// The PMU engine: per frame, the model set-up (pmu_frame), the trials in parallel blocks
// (pmu_block / pmu_fcl), the summaries (pmu_statistics) and the GUF (pmu_guf).
#include "sepmon/monitor/pmu_engine.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "sepmon/geometry/capsule_distance.hpp"
#include "sepmon/monitor/pmu_block.hpp"
#include "sepmon/monitor/pmu_fcl.hpp"
#include "sepmon/monitor/pmu_frame.hpp"
#include "sepmon/monitor/pmu_guf.hpp"
#include "sepmon/monitor/pmu_sampler.hpp"
#include "sepmon/monitor/pmu_statistics.hpp"

namespace sepmon::monitor {

const char* toString(PmuEngineKind kind) {
  switch (kind) {
    case PmuEngineKind::kFast:
      return "fast";
    case PmuEngineKind::kFcl:
      return "fcl";
  }
  return "?";
}

PmuEngineKind pmuEngineFromString(const std::string& name) {
  if (name == "fast") return PmuEngineKind::kFast;
  if (name == "fcl") return PmuEngineKind::kFcl;
  throw std::invalid_argument("unknown PMU engine '" + name + "' (expected fast or fcl)");
}

void PmuOptions::validate() const {
  if (trials < 2) throw std::invalid_argument("PMU option 'trials' must be >= 2");
  if (static_cast<unsigned long long>(trials) > pmu::kMaxTrials)
    throw std::invalid_argument("PMU option 'trials' must be <= 2^40 (the counter layout)");
  if (!(coverage > 0.0 && coverage < 1.0))
    throw std::invalid_argument("PMU option 'coverage' must be in (0, 1)");
  if (guf_ndig < 1) throw std::invalid_argument("PMU option 'guf_ndig' must be >= 1");
  if (robot == RobotPerturbation::kExactFk && engine != PmuEngineKind::kFcl)
    throw std::invalid_argument(
        "PMU option 'robot': a forward kinematics per trial is only available with the fcl "
        "engine");
  // The interval needs q ≤ M − 1 (uncertainty::summarizeSorted): M ≥ 1/(1 − p) roughly.
  auto enough = [&](long m) {
    return std::floor(coverage * static_cast<double>(m) + 0.5) + 1 <= static_cast<double>(m);
  };
  if (!enough(trials))
    throw std::invalid_argument("PMU option 'trials' is too small for the coverage probability");
  if (link_trials < 0) throw std::invalid_argument("PMU option 'link_trials' must be >= 0");
  if (link_trials > 0 && !enough(std::min(link_trials, trials)))
    throw std::invalid_argument(
        "PMU option 'link_trials' is too small for the coverage probability");
}

struct PmuEngine::Impl {
  const geometry::RobotModel* model;
  PmuOptions options;
  pmu::PmuFrameBuilder builder;
  pmu::PmuFrame frame;
  // Per thread slot of the arena (tbb::this_task_arena::current_thread_index), grown for each
  // frame before the parallel loop: a thread allocates nothing in the loop, whichever blocks
  // it takes (per-thread storage made on a thread's first block made "warmed up" depend on
  // the scheduling).
  std::vector<pmu::BlockWorkspace> workspaces;
  std::vector<std::unique_ptr<pmu::FclBlockEvaluator>> fcl;
  std::vector<double> samples;       // global minimum (M), then link l at M + l·link_trials
  long link_trials = 0;              // of the current compute
  std::vector<int> block_pairs;      // (pair, trial) distances evaluated per block
  std::vector<int> block_keypoints;  // non-constant keypoints drawn per block
  std::vector<double> kept_global;
  std::vector<std::vector<double>> kept_links;

  Impl(const geometry::RobotModel& m, const PmuOptions& o) : model(&m), options(o), builder(m) {}

  double* global() { return samples.data(); }
  double* link(int l) {
    return samples.data() + options.trials + static_cast<std::size_t>(l) * link_trials;
  }
  void runTrials(std::uint64_t stream);
  void summarize(const pmu::PmuFrame& f, double lambda, PmuResult& out);
};

void PmuEngine::Impl::runTrials(std::uint64_t stream) {
  const long m = options.trials;
  const long blocks = (m + pmu::kBlockTrials - 1) / pmu::kBlockTrials;
  const long link_blocks = (link_trials + pmu::kBlockTrials - 1) / pmu::kBlockTrials;
  const int links = frame.links;
  const std::size_t size = static_cast<std::size_t>(m + links * link_trials);
  if (samples.size() < size) samples.resize(size);
  block_pairs.assign(static_cast<std::size_t>(blocks), 0);
  block_keypoints.assign(static_cast<std::size_t>(blocks), 0);
  const bool fast = options.engine == PmuEngineKind::kFast;
  const auto slots = static_cast<std::size_t>(tbb::this_task_arena::max_concurrency());
  if (workspaces.size() < slots) workspaces.resize(slots);
  if (!fast && fcl.size() < slots) fcl.resize(slots);
  for (std::size_t s = 0; s < slots; ++s) {
    workspaces[s].begin(frame, pmu::kBlockTrials);
    if (fast) continue;
    if (!fcl[s]) fcl[s] = std::make_unique<pmu::FclBlockEvaluator>(*model);
    fcl[s]->reserve(frame);
  }
  // One block per task (simple_partitioner, grain 1): each block writes only its own slice,
  // so the samples do not depend on how TBB spreads the blocks over threads.
  tbb::parallel_for(
      tbb::blocked_range<long>(0, blocks, 1),
      [&](const tbb::blocked_range<long>& range) {
        const auto slot = static_cast<std::size_t>(tbb::this_task_arena::current_thread_index());
        assert(slot < workspaces.size());
        pmu::BlockWorkspace& ws = workspaces[slot];
        for (long b = range.begin(); b < range.end(); ++b) {
          const long t0 = b * pmu::kBlockTrials;
          const int count = static_cast<int>(std::min<long>(pmu::kBlockTrials, m - t0));
          const auto first = static_cast<std::uint64_t>(t0);
          const bool per_link = b < link_blocks;
          if (fast) {
            const pmu::Selection& selection = per_link ? frame.per_link : frame.global;
            pmu::evaluateFastBlock(frame, selection, options.seed, stream, first, count, ws);
            block_pairs[static_cast<std::size_t>(b)] = ws.pair_trials;
          } else {
            fcl[slot]->evaluate(frame, builder.links(), options.seed, stream, first, count,
                                options.robot, ws);
            block_pairs[static_cast<std::size_t>(b)] = static_cast<int>(frame.pairs.size()) * count;
            ws.globalFromLinks(frame);
          }
          block_keypoints[static_cast<std::size_t>(b)] = ws.keypoints_drawn * count;
          std::copy(ws.global_min.begin(), ws.global_min.begin() + count, global() + t0);
          const int link_count =
              per_link ? static_cast<int>(std::min<long>(count, link_trials - t0)) : 0;
          for (int l = 0; link_count > 0 && l < links; ++l) {
            const double* src =
                ws.link_min.data() + static_cast<std::size_t>(l) * pmu::kBlockTrials;
            std::copy(src, src + link_count, link(l) + t0);
          }
        }
      },
      tbb::simple_partitioner());
}

void PmuEngine::Impl::summarize(const pmu::PmuFrame& f, double lambda, PmuResult& out) {
  const long m = options.trials;
  const int links = f.links;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int rows = link_trials > 0 ? 1 + links : 1;
  if (options.keep_samples) {
    kept_global.assign(global(), global() + m);
    kept_links.resize(static_cast<std::size_t>(links));
    for (int l = 0; l < links; ++l)
      kept_links[static_cast<std::size_t>(l)].assign(link(l), link(l) + link_trials);
  }
  out.links.resize(link_trials > 0 ? static_cast<std::size_t>(links) : 0);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, rows, 1),
      [&](const tbb::blocked_range<int>& range) {
        for (int r = range.begin(); r < range.end(); ++r) {
          if (r == 0) {
            const double nominal = f.pairs[static_cast<std::size_t>(f.closest_pair)].nominal;
            out.global = pmu::summarizeDistance(global(), m, options.coverage, lambda, nominal);
            continue;
          }
          double nominal = kInf;
          for (int i = f.link_pairs[static_cast<std::size_t>(r - 1)];
               i < f.link_pairs[static_cast<std::size_t>(r)]; ++i)
            nominal = std::min(nominal, f.pairs[static_cast<std::size_t>(i)].nominal);
          out.links[static_cast<std::size_t>(r - 1)] =
              pmu::summarizeDistance(link(r - 1), link_trials, options.coverage, lambda, nominal);
        }
      },
      tbb::simple_partitioner());
}

PmuEngine::PmuEngine(const geometry::RobotModel& model, PmuOptions options) {
  options.validate();
  impl_ = std::make_unique<Impl>(model, options);
}

PmuEngine::~PmuEngine() = default;
PmuEngine::PmuEngine(PmuEngine&&) noexcept = default;
PmuEngine& PmuEngine::operator=(PmuEngine&&) noexcept = default;

const PmuOptions& PmuEngine::options() const { return impl_->options; }
const std::vector<int>& PmuEngine::links() const { return impl_->builder.links(); }
const std::vector<double>& PmuEngine::globalSamples() const { return impl_->kept_global; }
const std::vector<double>& PmuEngine::linkSamples(int i) const {
  return impl_->kept_links.at(static_cast<std::size_t>(i));
}

void PmuEngine::compute(const PmuInput& input, double lambda, std::uint64_t stream,
                        PmuResult& out) {
  Impl& im = *impl_;
  if (!std::isfinite(lambda)) throw std::invalid_argument("PMU: 'lambda' must be finite");
  pmu::PruneSettings prune;
  prune.enabled = im.options.prune && im.options.engine == PmuEngineKind::kFast;
  im.builder.build(input, prune, im.frame);
  const pmu::PmuFrame& f = im.frame;
  im.link_trials = im.options.per_link ? (im.options.link_trials > 0
                                              ? std::min(im.options.link_trials, im.options.trials)
                                              : im.options.trials)
                                       : 0;

  out.lambda = lambda;
  out.trials = im.options.trials;
  out.link_trials = im.link_trials;
  out.pairs_total = static_cast<int>(f.pairs.size());
  out.pairs_kept = im.link_trials > 0 ? f.per_link.pairs_kept : 0;
  out.pairs_kept_global = f.global.pairs_kept;
  out.inputs_total = 0;
  for (const pmu::KeypointTerm& kt : f.keypoints) out.inputs_total += kt.constant() ? 0 : 3;
  const int joint_inputs = f.joints_drawn ? static_cast<int>((f.sigma_q.array() > 0.0).count()) : 0;
  out.inputs_total += joint_inputs;
  out.inputs_kept = im.link_trials > 0 ? 3 * f.per_link.keypoints_kept + joint_inputs : 0;
  out.inputs_kept_global = 3 * f.global.keypoints_kept + joint_inputs;
  out.inputs_sampled = 0.0;
  out.inputs_sampled_global = 0.0;
  out.has_distance = f.closest_pair >= 0;
  out.pairs_evaluated = 0.0;
  if (!out.has_distance) {
    out.links.clear();
    out.closest_link = out.closest_segment = -1;
    out.guf = PmuGuf{};
    if (im.options.keep_samples) {
      im.kept_global.clear();
      im.kept_links.assign(static_cast<std::size_t>(f.links), {});
    }
    return;
  }

  im.runTrials(stream);
  double pair_trials = 0.0;
  for (int n : im.block_pairs) pair_trials += static_cast<double>(n);
  out.pairs_evaluated = pair_trials / static_cast<double>(im.options.trials);
  // Inputs drawn per trial: the per-link blocks (the first link_trials trials, whole blocks)
  // and the others.
  const long link_blocks = (im.link_trials + pmu::kBlockTrials - 1) / pmu::kBlockTrials;
  const long link_block_trials = std::min(link_blocks * pmu::kBlockTrials, im.options.trials);
  double link_drawn = 0.0, global_drawn = 0.0;
  for (std::size_t b = 0; b < im.block_keypoints.size(); ++b)
    (static_cast<long>(b) < link_blocks ? link_drawn : global_drawn) += im.block_keypoints[b];
  if (link_block_trials > 0)
    out.inputs_sampled = 3.0 * link_drawn / static_cast<double>(link_block_trials) + joint_inputs;
  if (im.options.trials > link_block_trials)
    out.inputs_sampled_global =
        3.0 * global_drawn / static_cast<double>(im.options.trials - link_block_trials) +
        joint_inputs;

  const pmu::PairTerm& closest = f.pairs[static_cast<std::size_t>(f.closest_pair)];
  const pmu::RobotTerm& rt = f.robots[static_cast<std::size_t>(closest.robot)];
  const pmu::HumanTerm& ht = f.humans[static_cast<std::size_t>(closest.human)];
  out.closest_link = rt.link;
  out.closest_segment = ht.segment;
  const geometry::ShapeDistance witness =
      geometry::distance(geometry::Capsule{rt.a, rt.b, rt.radius}, ht.nominal);
  out.p_robot = witness.p1;
  out.p_human = witness.p2;

  im.summarize(f, lambda, out);

  out.guf = PmuGuf{};
  if (im.options.guf)
    out.guf = pmu::lawOfPropagationOfMinimum(f, im.options.coverage, im.options.guf_ndig,
                                             out.global.lo, out.global.hi);
}

}  // namespace sepmon::monitor
