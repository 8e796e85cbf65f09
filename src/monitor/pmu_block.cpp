// Draws of a block of trials (one code path for both engines) and the fast engine's block.
#include "sepmon/monitor/pmu_block.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "sepmon/monitor/pmu_sampler.hpp"

namespace sepmon::monitor::pmu {
namespace {

constexpr std::size_t B = kBlockTrials;
constexpr std::size_t C = kBlockChunks;

template <typename T>
void grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n, T{});
}

}  // namespace

void BlockWorkspace::begin(const PmuFrame& frame, int trials) {
  assert(trials > 0 && trials <= kBlockTrials);
  const std::size_t nq = static_cast<std::size_t>(std::max(frame.nq, 3));
  const std::size_t nr = frame.robots.size();
  const std::size_t nh = frame.humans.size();
  grow(keypoints, 3 * frame.keypoints.size() * B);
  grow(joints, nq * B);
  grow(robot_ends, 6 * nr * B);
  grow(robot_cores, 5 * nr * B);
  grow(human_ends, 3 * nh * B);
  grow(human_cores, 5 * nh * B);
  grow(link_min, static_cast<std::size_t>(std::max(frame.links, 1)) * B);
  grow(global_min, B);
  grow(normals, 3 * B);
  grow(words, static_cast<std::size_t>(slotWordsSize(static_cast<int>(nq), kBlockTrials)));
  grow(outside, B);
  grow(keypoint_ready, frame.keypoints.size());
  grow(robot_ready, nr);
  grow(human_ready, nh);
  grow(keypoint_reach, frame.keypoints.size());
  grow(keypoint_chunk_reach, C * frame.keypoints.size());
  grow(human_chunk_reach, C * nh);
  grow(block_kept, frame.pairs.size());
  count = trials;
  std::fill(outside.begin(), outside.begin() + static_cast<std::ptrdiff_t>(B), 0);
  std::fill(keypoint_ready.begin(), keypoint_ready.end(), 0);
  std::fill(human_ready.begin(), human_ready.end(), 0);
  joints_ready = false;
  joint_reach = 0.0;
  std::fill(joint_chunk_reach, joint_chunk_reach + C, 0.0);
  // Robot ends without joint draws are the same in every block of a frame: keep them.
  if (frame.joints_drawn || robot_stamp != frame.stamp || robot_frame != &frame) {
    std::fill(robot_ready.begin(), robot_ready.end(), 0);
    robot_stamp = frame.stamp;
    robot_frame = &frame;
  }
}

void BlockWorkspace::globalFromLinks(const PmuFrame& frame) {
  if (frame.links < 1) {
    std::fill(global_min.begin(), global_min.begin() + count,
              std::numeric_limits<double>::infinity());
    return;
  }
  std::copy(link_min.begin(), link_min.begin() + count, global_min.begin());
  for (int l = 1; l < frame.links; ++l) {
    const double* src = link_min.data() + static_cast<std::size_t>(l) * B;
    for (int i = 0; i < count; ++i) global_min[i] = std::min(global_min[i], src[i]);
  }
}

SegmentBlock BlockWorkspace::humanSegment(const PmuFrame& frame, int h) const {
  const HumanTerm& term = frame.humans[static_cast<std::size_t>(h)];
  const double* kb = keypoints.data() + 3 * static_cast<std::size_t>(term.b) * B;
  if (term.extension > 0.0) {
    const double* e = human_ends.data() + 3 * static_cast<std::size_t>(h) * B;
    return {kb, kb + B, kb + 2 * B, e, e + B, e + 2 * B};
  }
  const double* ka = keypoints.data() + 3 * static_cast<std::size_t>(term.a) * B;
  return {ka, ka + B, ka + 2 * B, kb, kb + B, kb + 2 * B};
}

SegmentBlock BlockWorkspace::robotSegment(int r) const {
  const double* e = robot_ends.data() + 6 * static_cast<std::size_t>(r) * B;
  return {e, e + B, e + 2 * B, e + 3 * B, e + 4 * B, e + 5 * B};
}

CoreBlock BlockWorkspace::humanCore(const PmuFrame& frame, int h) const {
  const SegmentBlock s = humanSegment(frame, h);
  const double* c = human_cores.data() + 5 * static_cast<std::size_t>(h) * B;
  return {s.ax, s.ay, s.az, c, c + B, c + 2 * B, c + 3 * B, c + 4 * B};
}

CoreBlock BlockWorkspace::robotCore(int r) const {
  const SegmentBlock s = robotSegment(r);
  const double* c = robot_cores.data() + 5 * static_cast<std::size_t>(r) * B;
  return {s.ax, s.ay, s.az, c, c + B, c + 2 * B, c + 3 * B, c + 4 * B};
}

void sampleKeypoints(const PmuFrame& frame, const Selection* selection, std::uint64_t seed,
                     std::uint64_t stream, std::uint64_t t0, BlockWorkspace& ws) {
  const int n = ws.count;
  const double box_sq = frame.k * frame.k;
  for (std::size_t t = 0; t < frame.keypoints.size(); ++t) {
    const KeypointTerm& kt = frame.keypoints[t];
    if (ws.keypoint_ready[t]) continue;
    if (selection && !selection->keypoint_drawn[t] && !kt.constant()) continue;
    double* x = ws.keypoints.data() + 3 * t * B;
    if (kt.constant()) {
      std::fill(x, x + n, kt.mean.x());
      std::fill(x + B, x + B + n, kt.mean.y());
      std::fill(x + 2 * B, x + 2 * B + n, kt.mean.z());
    } else {
      double* z = ws.normals.data();
      drawSlotNormals(seed, stream, kt.keypoint, 3, t0, n, z, kBlockTrials, ws.words.data());
      affineDraws(kt.mean, kt.factor, z, z + B, z + 2 * B, box_sq, n, x, x + B, x + 2 * B,
                  ws.outside.data());
    }
    ws.keypoint_ready[t] = 1;
  }
}

void sampleJoints(const PmuFrame& frame, std::uint64_t seed, std::uint64_t stream, std::uint64_t t0,
                  BlockWorkspace& ws) {
  if (!frame.joints_drawn || ws.joints_ready) return;
  drawSlotNormals(seed, stream, kJointSlot, frame.nq, t0, ws.count, ws.joints.data(), kBlockTrials,
                  ws.words.data());
  ws.joint_reach =
      std::sqrt(markOutside(ws.joints.data(), frame.nq, kBlockTrials, frame.k * frame.k, ws.count,
                            ws.outside.data(), ws.joint_chunk_reach));
  for (double& r : ws.joint_chunk_reach) r = std::sqrt(r);
  ws.joints_ready = true;
}

void prepareRobot(const PmuFrame& frame, int r, BlockWorkspace& ws) {
  const auto ri = static_cast<std::size_t>(r);
  if (ws.robot_ready[ri]) return;
  assert(!frame.joints_drawn || ws.joints_ready);
  const int n = ws.count;
  const RobotTerm& rt = frame.robots[ri];
  double* e = ws.robot_ends.data() + 6 * ri * B;
  // Without joint draws the ends are constants: fill the whole block, so that later
  // (shorter) blocks of the frame reuse them.
  const int m = frame.joints_drawn ? n : kBlockTrials;
  for (std::size_t c = 0; c < 3; ++c) {
    if (frame.joints_drawn) {
      linearEndpoint(rt.a[static_cast<Eigen::Index>(c)],
                     rt.Ga.row(static_cast<Eigen::Index>(c)).data(), frame.nq, ws.joints.data(),
                     kBlockTrials, n, e + c * B);
      linearEndpoint(rt.b[static_cast<Eigen::Index>(c)],
                     rt.Gb.row(static_cast<Eigen::Index>(c)).data(), frame.nq, ws.joints.data(),
                     kBlockTrials, n, e + (3 + c) * B);
    } else {
      std::fill(e + c * B, e + (c + 1) * B, rt.a[static_cast<Eigen::Index>(c)]);
      std::fill(e + (3 + c) * B, e + (4 + c) * B, rt.b[static_cast<Eigen::Index>(c)]);
    }
  }
  double* core = ws.robot_cores.data() + 5 * ri * B;
  prepareCore(ws.robotSegment(r), m, core, core + B, core + 2 * B, core + 3 * B, core + 4 * B);
  ws.robot_ready[ri] = 1;
}

void sampleRobot(const PmuFrame& frame, std::uint64_t seed, std::uint64_t stream, std::uint64_t t0,
                 BlockWorkspace& ws) {
  sampleJoints(frame, seed, stream, t0, ws);
  for (std::size_t r = 0; r < frame.robots.size(); ++r)
    prepareRobot(frame, static_cast<int>(r), ws);
}

void prepareHuman(const PmuFrame& frame, int h, BlockWorkspace& ws) {
  const auto hi = static_cast<std::size_t>(h);
  if (ws.human_ready[hi]) return;
  const HumanTerm& term = frame.humans[hi];
  assert(ws.keypoint_ready[static_cast<std::size_t>(term.a)] &&
         ws.keypoint_ready[static_cast<std::size_t>(term.b)]);
  if (term.extension > 0.0) {
    const double* ka = ws.keypoints.data() + 3 * static_cast<std::size_t>(term.a) * B;
    const double* kb = ws.keypoints.data() + 3 * static_cast<std::size_t>(term.b) * B;
    double* e = ws.human_ends.data() + 3 * hi * B;
    extensionEnds({ka, ka + B, ka + 2 * B, kb, kb + B, kb + 2 * B}, term.extension, ws.count, e,
                  e + B, e + 2 * B);
  }
  double* core = ws.human_cores.data() + 5 * hi * B;
  prepareCore(ws.humanSegment(frame, h), ws.count, core, core + B, core + 2 * B, core + 3 * B,
              core + 4 * B);
  ws.human_ready[hi] = 1;
}

void prepareHumans(const PmuFrame& frame, BlockWorkspace& ws) {
  for (std::size_t h = 0; h < frame.humans.size(); ++h)
    prepareHuman(frame, static_cast<int>(h), ws);
}

namespace {

// The block's own pruning among the pairs `selection` keeps: with every input's largest
// displacement in this block (drawn keypoints: measured; undrawn ones: the sampler's hard
// bound; the robot: ‖G‖·max ‖z_q‖), a pair whose smallest distance exceeds the smallest
// largest distance of its group in every trial of the block cannot be the group's minimum.
// Valid only when no drawn input left the box (else the frame's pruning is void anyway).
// Also the reaches per chunk (keypoints, and the human capsules from them) for the branch and
// bound.
void pruneBlock(const PmuFrame& frame, const Selection& selection, BlockWorkspace& ws) {
  const double hard = kKeypointDrawBound;
  for (std::size_t t = 0; t < frame.keypoints.size(); ++t) {
    const KeypointTerm& kt = frame.keypoints[t];
    double* chunk = ws.keypoint_chunk_reach.data() + t * C;
    if (!ws.keypoint_ready[t] || kt.constant()) {
      ws.keypoint_reach[t] = ws.keypoint_ready[t] ? 0.0 : kt.spread * hard;
      std::fill(chunk, chunk + C, ws.keypoint_reach[t]);
      continue;
    }
    const double* x = ws.keypoints.data() + 3 * t * B;
    ws.keypoint_reach[t] = largestDisplacement(x, x + B, x + 2 * B, kt.mean, ws.count, chunk);
  }
  for (std::size_t h = 0; h < frame.humans.size(); ++h) {
    const HumanTerm& ht = frame.humans[h];
    const double* ra = ws.keypoint_chunk_reach.data() + static_cast<std::size_t>(ht.a) * C;
    const double* rb = ws.keypoint_chunk_reach.data() + static_cast<std::size_t>(ht.b) * C;
    for (std::size_t c = 0; c < C; ++c)
      ws.human_chunk_reach[h * C + c] = humanReach(frame, ht, ra[c], rb[c]);
  }
  auto reach = [&](const PairTerm& p) {
    const HumanTerm& h = frame.humans[static_cast<std::size_t>(p.human)];
    return pairReach(frame, p, ws.keypoint_reach[static_cast<std::size_t>(h.a)],
                     ws.keypoint_reach[static_cast<std::size_t>(h.b)],
                     frame.robots[static_cast<std::size_t>(p.robot)].spread * ws.joint_reach);
  };
  const int np = static_cast<int>(frame.pairs.size());
  const int groups = selection.per_link ? frame.links : 1;
  for (int g = 0; g < groups; ++g) {
    const int begin = selection.per_link ? frame.link_pairs[static_cast<std::size_t>(g)] : 0;
    const int end = selection.per_link ? frame.link_pairs[static_cast<std::size_t>(g) + 1] : np;
    double limit = std::numeric_limits<double>::infinity();
    for (int i = begin; i < end; ++i) {
      if (!selection.pair_kept[static_cast<std::size_t>(i)]) continue;
      const PairTerm& p = frame.pairs[static_cast<std::size_t>(i)];
      limit = std::min(limit, p.nominal + reach(p));
    }
    limit += kPruneMargin;
    for (int i = begin; i < end; ++i) {
      const PairTerm& p = frame.pairs[static_cast<std::size_t>(i)];
      ws.block_kept[static_cast<std::size_t>(i)] =
          selection.pair_kept[static_cast<std::size_t>(i)] && p.nominal - reach(p) <= limit;
    }
  }
}

}  // namespace

bool evaluateFastBlock(const PmuFrame& frame, const Selection& selection, std::uint64_t seed,
                       std::uint64_t stream, std::uint64_t t0, int count, BlockWorkspace& ws) {
  ws.begin(frame, count);
  sampleKeypoints(frame, &selection, seed, stream, t0, ws);
  sampleJoints(frame, seed, stream, t0, ws);
  const bool fallback = std::any_of(ws.outside.begin(), ws.outside.begin() + count,
                                    [](unsigned char o) { return o != 0; });
  // A drawn input left the box: the pruning bounds do not hold for this block, so it is
  // evaluated exactly as the unpruned engine would (every input drawn, every pair).
  const Selection* used = fallback ? nullptr : &selection;
  if (fallback) sampleKeypoints(frame, nullptr, seed, stream, t0, ws);
  const std::size_t np = frame.pairs.size();
  const bool block_pruning = !fallback && selection.pruned;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  ws.pair_trials = 0;
  // Per-link minima: every link's, exact; else only the global one (pruned for it alone).
  const bool links_exact = !block_pruning || selection.per_link;
  if (links_exact)
    std::fill(ws.link_min.begin(),
              ws.link_min.begin() + static_cast<std::ptrdiff_t>(frame.links * B), kInf);
  else
    std::fill(ws.global_min.begin(), ws.global_min.begin() + count, kInf);
  // The robot ends and both capsules' cores only for the pairs the block evaluates.
  auto evaluate = [&](const PairTerm& p, int first, int n, double* dmin) {
    const RobotTerm& rt = frame.robots[static_cast<std::size_t>(p.robot)];
    const HumanTerm& ht = frame.humans[static_cast<std::size_t>(p.human)];
    prepareRobot(frame, p.robot, ws);
    prepareHuman(frame, p.human, ws);
    accumulatePairMinimum(ws.robotCore(p.robot).at(first), ws.humanCore(frame, p.human).at(first),
                          rt.radius + ht.radius, n, dmin + first);
    ws.pair_trials += n;
  };
  if (!block_pruning) {
    for (std::size_t i = 0; i < np; ++i) {
      if (used && !selection.pair_kept[i]) continue;
      const PairTerm& p = frame.pairs[i];
      const int link = frame.robots[static_cast<std::size_t>(p.robot)].link;
      evaluate(p, 0, count, ws.link_min.data() + static_cast<std::size_t>(link) * B);
    }
  } else {
    pruneBlock(frame, selection, ws);
    // Branch and bound, nearest pairs first: a chunk of trials skips pair p when p's smallest
    // distance over the chunk (nominal − its reach there) exceeds every minimum of p's group
    // found so far in the chunk's trials; the minima only decrease, so p is then not the
    // group's minimum in any of them (margin: as the frame's pruning).
    const int chunks = (count + kChunkTrials - 1) / kChunkTrials;
    for (int i : frame.by_nominal) {
      if (!ws.block_kept[static_cast<std::size_t>(i)]) continue;
      const PairTerm& p = frame.pairs[static_cast<std::size_t>(i)];
      const RobotTerm& rt = frame.robots[static_cast<std::size_t>(p.robot)];
      double* dmin = selection.per_link ? ws.link_min.data() + static_cast<std::size_t>(rt.link) * B
                                        : ws.global_min.data();
      const double* human = ws.human_chunk_reach.data() + static_cast<std::size_t>(p.human) * C;
      int run = -1;  // first chunk of the current run of chunks to evaluate
      for (int c = 0; c <= chunks; ++c) {
        bool needed = false;
        if (c < chunks) {
          const int first = c * kChunkTrials;
          const int n = std::min(kChunkTrials, count - first);
          double largest = dmin[first];
          for (int k = 1; k < n; ++k) largest = std::max(largest, dmin[first + k]);
          const double bound =
              p.nominal - (rt.spread * ws.joint_chunk_reach[c] + human[c]) - kPruneMargin;
          needed = bound <= largest;
        }
        if (needed && run < 0) run = c;
        if (!needed && run >= 0) {
          const int first = run * kChunkTrials;
          evaluate(p, first, std::min(c * kChunkTrials, count) - first, dmin);
          run = -1;
        }
      }
    }
  }
  if (links_exact) ws.globalFromLinks(frame);
  return fallback;
}

}  // namespace sepmon::monitor::pmu
