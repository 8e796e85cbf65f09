#pragma once
// The fast engine's inner loop: closed-form capsule–capsule distances over a block of trials
// in structure-of-arrays layout (one array per coordinate), branch-free so that the compiler
// vectorises it (AVX-512 / AVX2 clones chosen at run time, SSE2 otherwise).
#include "sepmon/common/types.hpp"

namespace sepmon::monitor::pmu {

/// Trials per chunk of the fast engine's branch-and-bound (two AVX-512 vectors of doubles):
/// the unit in which a block skips a pair (docs/pmu.md §3).
inline constexpr int kChunkTrials = 16;

/// Core segments a–b of one capsule over a block of trials: a = (ax[i], ay[i], az[i]).
struct SegmentBlock {
  const double* ax = nullptr;
  const double* ay = nullptr;
  const double* az = nullptr;
  const double* bx = nullptr;
  const double* by = nullptr;
  const double* bz = nullptr;
};

/// A core segment prepared for the pair kernel: start a, direction d = b − a, |d|² and
/// 1/|d|² (0 for a point). Computed once per capsule and block, used by all its pairs.
struct CoreBlock {
  const double* ax = nullptr;
  const double* ay = nullptr;
  const double* az = nullptr;
  const double* dx = nullptr;
  const double* dy = nullptr;
  const double* dz = nullptr;
  const double* len_sq = nullptr;
  const double* inv_len_sq = nullptr;
  /// The same core from trial i on.
  CoreBlock at(int i) const {
    return {ax + i, ay + i, az + i, dx + i, dy + i, dz + i, len_sq + i, inv_len_sq + i};
  }
};

/// Fills d, |d|², 1/|d|² of `segment` (n trials) into out[0 … 4] (5 arrays of n).
void prepareCore(const SegmentBlock& segment, int n, double* dx, double* dy, double* dz,
                 double* len_sq, double* inv_len_sq);

/// dmin[i] = min(dmin[i], |closest points of core1_i and core2_i| − radius_sum) for i < n: the
/// segment–segment closest points of Ericson (RTCD §5.1.9) with clamped parameters, the
/// degenerate (point) and parallel cases selected without branches.
void accumulatePairMinimum(const CoreBlock& c1, const CoreBlock& c2, double radius_sum, int n,
                           double* dmin);

/// Distal extension capsule ends: e_i = b_i + extension·(b_i − a_i)/|b_i − a_i| (e_i = b_i
/// when a_i = b_i), the same arithmetic as geometry::buildHumanCapsules.
void extensionEnds(const SegmentBlock& ab, double extension, int n, double* ex, double* ey,
                   double* ez);

/// Linearised endpoint: x[i] = x0 + Σ_j J[j]·z[j·ld + i] for one coordinate (J: nz values).
void linearEndpoint(double x0, const double* J, int nz, const double* z, int ld, int n, double* x);

/// Keypoint draws p_i = mean + L·z_i (z_c: the c-th normal of every trial) into x, y, z, with
/// z_i clamped radially to ‖z_i‖ ≤ radius (z_i·radius/‖z_i‖ beyond).
void affineDraws(const Vec3& mean, const Mat3& L, const double* z0, const double* z1,
                 const double* z2, double radius, int n, double* x, double* y, double* z);

/// max_i Σ_j z[j·ld + i]² for nz normals per trial (n ≤ 256); with chunk_largest_sq, also
/// the largest over each kChunkTrials trials (⌈n/16⌉ values).
double largestSquaredNorm(const double* z, int nz, int ld, int n,
                          double* chunk_largest_sq = nullptr);

/// max_i |(x_i, y_i, z_i) − c| over n ≤ 256 trials: the block's largest displacement from c.
/// With chunk_largest, also the largest over each kChunkTrials trials (⌈n/16⌉ values).
double largestDisplacement(const double* x, const double* y, const double* z, const Vec3& c, int n,
                           double* chunk_largest = nullptr);

/// Scalar twin of the kernel (same formulas) for single evaluations: |core distance|.
double segmentDistance(const Vec3& a1, const Vec3& b1, const Vec3& a2, const Vec3& b2);

}  // namespace sepmon::monitor::pmu
