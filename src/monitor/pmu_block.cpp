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
  grow(keypoint_ready, frame.keypoints.size());
  grow(robot_ready, nr);
  grow(human_ready, nh);
  grow(keypoint_chunk_reach, C * frame.keypoints.size());
  grow(human_chunk_reach, C * nh);
  grow(human_reach_of, nh);
  grow(chunk_largest, C * static_cast<std::size_t>(std::max(frame.links, 1)));
  count = trials;
  std::fill(keypoint_ready.begin(), keypoint_ready.end(), 0);
  std::fill(human_ready.begin(), human_ready.end(), 0);
  std::fill(human_reach_of.begin(), human_reach_of.end(), 0);
  joints_ready = false;
  keypoints_drawn = 0;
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

namespace {

// Keypoint term t over the block: drawn, or filled for a constant keypoint; with its largest
// displacement per chunk.
void drawKeypoint(const PmuFrame& frame, std::size_t t, std::uint64_t seed, std::uint64_t stream,
                  std::uint64_t t0, BlockWorkspace& ws) {
  const int n = ws.count;
  const KeypointTerm& kt = frame.keypoints[t];
  double* x = ws.keypoints.data() + 3 * t * B;
  double* reach = ws.keypoint_chunk_reach.data() + t * C;
  if (kt.constant()) {
    std::fill(x, x + n, kt.mean.x());
    std::fill(x + B, x + B + n, kt.mean.y());
    std::fill(x + 2 * B, x + 2 * B + n, kt.mean.z());
    std::fill(reach, reach + C, 0.0);
  } else {
    double* z = ws.normals.data();
    drawSlotNormals(seed, stream, kt.keypoint, 3, t0, n, z, kBlockTrials, ws.words.data());
    affineDraws(kt.mean, kt.factor, z, z + B, z + 2 * B, kKeypointRadius, n, x, x + B, x + 2 * B);
    largestDisplacement(x, x + B, x + 2 * B, kt.mean, n, reach);
    ++ws.keypoints_drawn;
  }
  ws.keypoint_ready[t] = 1;
}

}  // namespace

void sampleKeypoints(const PmuFrame& frame, std::uint64_t seed, std::uint64_t stream,
                     std::uint64_t t0, BlockWorkspace& ws) {
  for (std::size_t t = 0; t < frame.keypoints.size(); ++t)
    if (!ws.keypoint_ready[t]) drawKeypoint(frame, t, seed, stream, t0, ws);
}

void sampleJoints(const PmuFrame& frame, std::uint64_t seed, std::uint64_t stream, std::uint64_t t0,
                  BlockWorkspace& ws) {
  if (!frame.joints_drawn || ws.joints_ready) return;
  drawSlotNormals(seed, stream, kJointSlot, frame.nq, t0, ws.count, ws.joints.data(), kBlockTrials,
                  ws.words.data());
  largestSquaredNorm(ws.joints.data(), frame.nq, kBlockTrials, ws.count, ws.joint_chunk_reach);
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

// humanReach of human term h per chunk, from its ends' measured reaches where they are drawn
// and their hard reach where not; recomputed when one of its ends has been drawn since.
const double* humanChunkReach(const PmuFrame& frame, int h, BlockWorkspace& ws) {
  const auto hi = static_cast<std::size_t>(h);
  const HumanTerm& ht = frame.humans[hi];
  const auto a = static_cast<std::size_t>(ht.a), b = static_cast<std::size_t>(ht.b);
  const auto state = static_cast<unsigned char>(1 + ws.keypoint_ready[a] + ws.keypoint_ready[b]);
  double* out = ws.human_chunk_reach.data() + hi * C;
  if (ws.human_reach_of[hi] == state) return out;
  const double* ra = ws.keypoint_chunk_reach.data() + a * C;
  const double* rb = ws.keypoint_chunk_reach.data() + b * C;
  const double hard_a = frame.keypoints[a].hardReach(), hard_b = frame.keypoints[b].hardReach();
  for (std::size_t c = 0; c < C; ++c)
    out[c] = humanReach(frame, ht, ws.keypoint_ready[a] ? ra[c] : hard_a,
                        ws.keypoint_ready[b] ? rb[c] : hard_b);
  ws.human_reach_of[hi] = state;
  return out;
}

}  // namespace

void evaluateFastBlock(const PmuFrame& frame, const Selection& selection, std::uint64_t seed,
                       std::uint64_t stream, std::uint64_t t0, int count, BlockWorkspace& ws) {
  ws.begin(frame, count);
  sampleJoints(frame, seed, stream, t0, ws);
  const bool pruning = selection.pruned;
  if (!pruning) sampleKeypoints(frame, seed, stream, t0, ws);
  const std::size_t np = frame.pairs.size();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  ws.pair_trials = 0;
  // Per-link minima: every link's, exact; else only the global one (pruned for it alone).
  const bool links_exact = !pruning || selection.per_link;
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
  if (!pruning) {
    for (std::size_t i = 0; i < np; ++i) {
      const PairTerm& p = frame.pairs[i];
      const int link = frame.robots[static_cast<std::size_t>(p.robot)].link;
      evaluate(p, 0, count, ws.link_min.data() + static_cast<std::size_t>(link) * B);
    }
  } else {
    // Branch and bound, nearest pairs first: a chunk of trials skips pair p when p's smallest
    // distance over the chunk (nominal − its reach there) exceeds every minimum of p's group
    // found so far in the chunk's trials; the minima only decrease, so p is then not the
    // group's minimum in any of them (margin: as the frame's pruning). The reach of an end
    // not yet drawn is its hard bound, valid for any draw; the first chunk that the hard
    // bound cannot skip draws both ends for the block and is tested again with their
    // measured reach.
    const int chunks = (count + kChunkTrials - 1) / kChunkTrials;
    // The largest current minimum of each group over each chunk, kept up to date as pairs are
    // evaluated: the test of a (pair, chunk) is then one comparison.
    const int groups = selection.per_link ? frame.links : 1;
    std::fill(ws.chunk_largest.begin(),
              ws.chunk_largest.begin() + static_cast<std::ptrdiff_t>(groups * C), kInf);
    for (int i : frame.by_nominal) {
      if (!selection.pair_kept[static_cast<std::size_t>(i)]) continue;
      const PairTerm& p = frame.pairs[static_cast<std::size_t>(i)];
      const RobotTerm& rt = frame.robots[static_cast<std::size_t>(p.robot)];
      const HumanTerm& ht = frame.humans[static_cast<std::size_t>(p.human)];
      const int group = selection.per_link ? rt.link : 0;
      double* dmin = selection.per_link ? ws.link_min.data() + static_cast<std::size_t>(rt.link) * B
                                        : ws.global_min.data();
      double* largest = ws.chunk_largest.data() + static_cast<std::size_t>(group) * C;
      const double* human = humanChunkReach(frame, p.human, ws);
      bool drawn = ws.keypoint_ready[static_cast<std::size_t>(ht.a)] &&
                   ws.keypoint_ready[static_cast<std::size_t>(ht.b)];
      int run = -1;  // first chunk of the current run of chunks to evaluate
      for (int c = 0; c <= chunks; ++c) {
        bool needed = false;
        if (c < chunks) {
          const double robot = rt.spread * ws.joint_chunk_reach[c] + kPruneMargin;
          needed = p.nominal - (robot + human[c]) <= largest[c];
          if (needed && !drawn) {
            for (int t : {ht.a, ht.b})
              if (!ws.keypoint_ready[static_cast<std::size_t>(t)])
                drawKeypoint(frame, static_cast<std::size_t>(t), seed, stream, t0, ws);
            drawn = true;
            human = humanChunkReach(frame, p.human, ws);
            needed = p.nominal - (robot + human[c]) <= largest[c];
          }
        }
        if (needed && run < 0) run = c;
        if (!needed && run >= 0) {
          const int first = run * kChunkTrials;
          const int end = std::min(c * kChunkTrials, count);
          evaluate(p, first, end - first, dmin);
          for (int k = run; k < c; ++k) {
            const int from = k * kChunkTrials;
            largest[k] = *std::max_element(dmin + from, dmin + std::min(from + kChunkTrials, end));
          }
          run = -1;
        }
      }
    }
  }
  if (links_exact) ws.globalFromLinks(frame);
}

}  // namespace sepmon::monitor::pmu
