#pragma once
// Random draws of the PMU engines (docs/pmu.md §2). Every input group (a keypoint, or the
// joint vector) of a trial has its own counters, so an input's draws do not depend on which
// other inputs are drawn — the pruned fast engine, the unpruned one and the FCL engine see the
// same values — nor on how the trials are split over threads.
//
// Generator: Philox4x32-10 (pmu_philox.hpp), key = (lo32(seed), hi32(seed)), counter
//   (lo32(N), hi16(N) | sub·2^16, lo32(stream), hi32(stream)),  N = trial·256 + slot < 2^48.
// Normal j of a slot is word j mod 4 of call sub = ⌊j/4⌋, turned into Φ⁻¹((m + ½)·2⁻³²) by a
// branch-free float32 quantile (wordNormal). Distinct (seed, stream, trial, slot, j) never share
// a word.
#include <cstdint>

namespace sepmon::monitor::pmu {

/// Counter slots per trial: slot k < kJointSlot is keypoint k, kJointSlot the joint vector.
inline constexpr int kSlotsPerTrial = 256;
inline constexpr int kJointSlot = kSlotsPerTrial - 1;
/// Trials per frame the counter layout distinguishes (N = trial·256 + slot < 2^48).
inline constexpr std::uint64_t kMaxTrials = std::uint64_t{1} << 40;
/// Normals per slot and trial the engines accept (the joints of a robot). The counter layout
/// would allow 4·2^16 (sub < 2^16).
inline constexpr int kMaxSlotNormals = 255;
/// Scratch words drawSlotNormals needs for n normals of `count` trials.
int slotWordsSize(int n, int count);

/// N of input group `slot` in trial `trial`.
inline std::uint64_t slotCounter(std::uint64_t trial, int slot) {
  return trial * static_cast<std::uint64_t>(kSlotsPerTrial) + static_cast<std::uint64_t>(slot);
}

/// Largest |z| a draw can have: |wordNormal| of the extreme words 0 and 2³² − 1 (u = 2⁻³³ and
/// 1 − 2⁻³³), 6.3379564 (Φ⁻¹(1 − 2⁻³³) = 6.3379578). The transform is monotone only up to its
/// last few ulps, so PmuSamplerTest computes all 2³² words and finds none larger. The frame's
/// pruning bounds the joint vector with it: ‖z_q‖ ≤ √n_q·kNormalDrawBound.
inline constexpr double kNormalDrawBound = 0x1.95a114p+2;
/// A keypoint's three normals z are clamped radially to ‖z‖ ≤ kKeypointRadius (z·7/‖z‖ beyond;
/// P(χ₃ > 7) = 1.3e-10, docs/pmu.md §2): the pruning's bound for a keypoint not yet drawn.
inline constexpr double kKeypointRadius = 7.0;

/// The normal of one 32-bit Philox word m: ≈ Φ⁻¹((m + ½)·2⁻³²) by a float32 quantile, relative
/// error ≤ 2e-6 (docs/pmu.md §2). The scalar form of the batched loop (the same bits).
double wordNormal(std::uint32_t word);
/// out[i] = wordNormal(words[i] mod 2³²), i < count: the vectorised loop.
void wordNormals(const std::uint64_t* words, int count, double* out);

/// The scalar reference: normal j (< kMaxSlotNormals) of input group `slot` in `trial`,
/// computed on its own from Random123's r123::Philox4x32.
double slotNormal(std::uint64_t seed, std::uint64_t stream, std::uint64_t trial, int slot, int j);

/// The batched form, bit-identical to slotNormal: n normals for each of `count` trials
/// t0 … t0 + count − 1 of one slot; out[j·ld + i] is normal j of trial t0 + i. Allocates
/// nothing; `words` is scratch of at least slotWordsSize(n, count) entries.
void drawSlotNormals(std::uint64_t seed, std::uint64_t stream, int slot, int n, std::uint64_t t0,
                     int count, double* out, int ld, std::uint64_t* words);

}  // namespace sepmon::monitor::pmu
