#pragma once
// Random draws of the PMU engines (docs/pmu.md §2). Every input group (a keypoint, or the
// joint vector) of a trial has its own counters, so an input's draws do not depend on which
// other inputs are drawn — the pruned fast engine, the unpruned one and the FCL engine see the
// same values — nor on how the trials are split over threads.
//
// Generator: Philox4x32-10 (pmu_philox.hpp), key = (lo32(seed), hi32(seed)), counter
//   (lo32(N), hi16(N) | sub·2^16, lo32(stream), hi32(stream)),  N = trial·256 + slot < 2^48.
// Normal j of a slot comes first from call sub = ⌊j/3⌋ (three normals per 128-bit call):
// word p = j mod 3 gives the top 32 bits of a 34-bit uniform, word 3 bits 10p … 10p + 9 its low
// 2 bits and the 8-bit layer of a 256-layer ziggurat. Its fast path accepts 98.5 % of these;
// the others continue in normal j's own redraw counters sub = 256·(j + 1) + k, k = 0, 1, …
// (uncertainty::detail::zigguratNormal with 64-bit words), so a redraw never shifts another
// normal. Distinct (seed, stream, trial, slot, j) never share a counter.
#include <cstdint>

namespace sepmon::monitor::pmu {

/// Counter slots per trial: slot k < kJointSlot is keypoint k, kJointSlot the joint vector.
inline constexpr int kSlotsPerTrial = 256;
inline constexpr int kJointSlot = kSlotsPerTrial - 1;
/// Trials per frame the counter layout distinguishes (N = trial·256 + slot < 2^48).
inline constexpr std::uint64_t kMaxTrials = std::uint64_t{1} << 40;
/// Normals per slot and trial: 3 per primary call, at most 256 primary calls; the redraw
/// counters of normal j exist for j < 255.
inline constexpr int kMaxSlotNormals = 255;
/// Scratch words drawSlotNormals needs for n normals of `count` trials.
int slotWordsSize(int n, int count);

/// N of input group `slot` in trial `trial`.
inline std::uint64_t slotCounter(std::uint64_t trial, int slot) {
  return trial * static_cast<std::uint64_t>(kSlotsPerTrial) + static_cast<std::uint64_t>(slot);
}

/// Largest |z| a draw can have: beyond the base layer's r = 3.654 only the tail, r − ln(U)/r
/// with a 53-bit uniform U ≥ 2⁻⁵⁴, so |z| ≤ r + 54·ln 2 / r ≈ 13.89. The engine's pruning uses it
/// for inputs it does not draw.
double normalDrawBound();

/// The scalar reference: normal j (< kMaxSlotNormals) of input group `slot` in `trial`,
/// computed on its own from Random123's r123::Philox4x32.
double slotNormal(std::uint64_t seed, std::uint64_t stream, std::uint64_t trial, int slot, int j);

/// The batched form, bit-identical to slotNormal: n normals for each of `count` trials
/// t0 … t0 + count − 1 of one slot; out[j·ld + i] is normal j of trial t0 + i. Allocates
/// nothing; `words` is scratch of at least slotWordsSize(n, count) entries.
void drawSlotNormals(std::uint64_t seed, std::uint64_t stream, int slot, int n, std::uint64_t t0,
                     int count, double* out, int ld, std::uint64_t* words);

}  // namespace sepmon::monitor::pmu
