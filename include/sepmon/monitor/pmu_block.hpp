#pragma once
// A block of Monte Carlo trials in structure-of-arrays layout: the draws (shared by both
// engines, so they see identical inputs) and the fast engine's evaluation of the block.
#include <cstdint>
#include <vector>

#include "sepmon/monitor/pmu_frame.hpp"
#include "sepmon/monitor/pmu_kernel.hpp"

namespace sepmon::monitor::pmu {

/// Trials per block: 256 keeps one pair's 16 arrays (≈ 32 KB) in L1.
inline constexpr int kBlockTrials = 256;
/// Chunks of kChunkTrials per block: the branch-and-bound's unit (docs/pmu.md §3).
inline constexpr int kBlockChunks = kBlockTrials / kChunkTrials;
static_assert(kBlockTrials % kChunkTrials == 0, "a block is whole chunks");

/// Per-thread buffers for one block; grows to the largest frame seen, then allocates nothing.
struct BlockWorkspace {
  int count = 0;                     // trials in the block
  std::vector<double> keypoints;     // [(3·t + c)·B + i]: KeypointTerm t, coordinate c
  std::vector<double> joints;        // [j·B + i]: z of joint j
  std::vector<double> robot_ends;    // [(6·r + c)·B + i]: RobotTerm r, a then b
  std::vector<double> robot_cores;   // [(5·r + c)·B + i]: d, |d|², 1/|d|² of RobotTerm r
  std::vector<double> human_ends;    // [(3·h + c)·B + i]: extension end of HumanTerm h
  std::vector<double> human_cores;   // [(5·h + c)·B + i]: d, |d|², 1/|d|² of HumanTerm h
  std::vector<double> link_min;      // [l·B + i]
  std::vector<double> global_min;    // [i]: the fast block's global minimum
  std::vector<double> normals;       // scratch: 3·B
  std::vector<std::uint64_t> words;  // scratch for the Philox words
  std::vector<unsigned char> keypoint_ready;    // [t]: KeypointTerm t holds this block's values
  std::vector<unsigned char> robot_ready;       // [r]: RobotTerm r's ends and core are set
  std::vector<unsigned char> human_ready;       // [h]: HumanTerm h's end and core are set
  std::vector<double> keypoint_chunk_reach;     // [t·kBlockChunks + c]: max displacement, m
  std::vector<double> human_chunk_reach;        // [h·kBlockChunks + c]: humanReach per chunk c
  std::vector<unsigned char> human_reach_of;    // [h]: 1 + ends drawn when human_chunk_reach was
                                                // computed (0: not yet)
  std::vector<double> chunk_largest;            // [g·kBlockChunks + c]: group g's largest
                                                // running minimum over chunk c
  double joint_chunk_reach[kBlockChunks] = {};  // max ‖z_q‖ per chunk
  int pair_trials = 0;      // (pair, trial) distances the last fast block evaluated
  int keypoints_drawn = 0;  // non-constant keypoints the last block drew
  bool joints_ready = false;
  std::uint64_t robot_stamp = 0;  // frame whose constant robot ends are cached
  const PmuFrame* robot_frame = nullptr;

  /// Starts a block of `trials` (≤ kBlockTrials) of `frame`: nothing drawn yet.
  void begin(const PmuFrame& frame, int trials);
  /// The human term h / robot term r over the block: its segment, and its prepared core.
  SegmentBlock humanSegment(const PmuFrame& frame, int h) const;
  SegmentBlock robotSegment(int r) const;
  CoreBlock humanCore(const PmuFrame& frame, int h) const;
  CoreBlock robotCore(int r) const;
  /// global_min of the block's trials from link_min: the smallest over the frame's links.
  void globalFromLinks(const PmuFrame& frame);
};

/// Draws (or fills, for constant keypoints) every keypoint term of trials t0 … t0 + count − 1.
void sampleKeypoints(const PmuFrame& frame, std::uint64_t seed, std::uint64_t stream,
                     std::uint64_t t0, BlockWorkspace& ws);
/// Draws the joint normals of the block if the frame draws joints (once), with their largest
/// norm per chunk.
void sampleJoints(const PmuFrame& frame, std::uint64_t seed, std::uint64_t stream, std::uint64_t t0,
                  BlockWorkspace& ws);
/// The linearised ends and the core of robot term r (once per block; the joints drawn).
void prepareRobot(const PmuFrame& frame, int r, BlockWorkspace& ws);
/// sampleJoints, then prepareRobot for every robot term (the FCL engine's block).
void sampleRobot(const PmuFrame& frame, std::uint64_t seed, std::uint64_t stream, std::uint64_t t0,
                 BlockWorkspace& ws);
/// Extension ends and core of human term h (once per block; its keypoints sampled).
void prepareHuman(const PmuFrame& frame, int h, BlockWorkspace& ws);
/// prepareHuman for every human term (the FCL engine's block).
void prepareHumans(const PmuFrame& frame, BlockWorkspace& ws);

/// The fast engine on one block: the minima of the groups of `selection` (per link, or only
/// the global one). With pruning, by branch and bound over the pairs `selection` keeps,
/// nearest first, per chunk of kChunkTrials trials against the minima found so far; a
/// keypoint is drawn only when a pair needs it (exact: docs/pmu.md §3). Without, over every
/// pair with every input drawn. Writes global_min, link_min (+inf for links without a kept
/// pair) when selection.per_link or without pruning, pair_trials and keypoints_drawn.
void evaluateFastBlock(const PmuFrame& frame, const Selection& selection, std::uint64_t seed,
                       std::uint64_t stream, std::uint64_t t0, int count, BlockWorkspace& ws);

}  // namespace sepmon::monitor::pmu
