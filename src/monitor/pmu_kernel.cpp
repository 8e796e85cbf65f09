// SoA capsule distance kernels. One formula (coreDistanceSq) serves the vector loops and the
// scalar twin; every case distinction is a select, so GCC if-converts and vectorises the loops
// (checked with -fopt-info-vec; see docs/pmu.md for the evidence). Per capsule and block the
// direction and 1/|d|² are prepared once, leaving one division and one sqrt per pair.
#include "sepmon/monitor/pmu_kernel.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace sepmon::monitor::pmu {
namespace {

// Squared length below which a core segment is a point (1e-12 m), as the geometry module.
constexpr double kDegenerateSq = 1e-24;
// a·e − b² below this fraction of a·e: parallel (sin θ < 1e-7), as the geometry module.
constexpr double kParallelRel = 1e-14;

inline double clamp01(double x) { return std::min(1.0, std::max(0.0, x)); }

// 1/|d|², 0 for a point.
inline double inverseLengthSq(double len_sq) {
  // Unconditional division on a safe denominator, then the select (a conditional division
  // may trap, which would keep GCC from if-converting the loop).
  const double inv = 1.0 / (len_sq <= kDegenerateSq ? 1.0 : len_sq);
  return len_sq <= kDegenerateSq ? 0.0 : inv;
}

// Squared distance of the closest points of segments p1 + s·d1 and p2 + t·d2, s, t ∈ [0, 1],
// given a = |d1|², e = |d2|² and their inverses (0 for a point). Same cases as Ericson's
// ClosestPtSegmentSegment, as selects:
//   both points: s = t = 0; first a point: s = 0, t = clamp(f/e); second a point: t = 0,
//   s = clamp(−c/a); otherwise s from the lines (0 when parallel), t for that s, and when t
//   leaves [0, 1] it is clamped and s re-solved.
inline double coreDistanceSq(double p1x, double p1y, double p1z, double d1x, double d1y, double d1z,
                             double a, double inv_a, double p2x, double p2y, double p2z, double d2x,
                             double d2y, double d2z, double e, double inv_e) {
  const double rx = p1x - p2x, ry = p1y - p2y, rz = p1z - p2z;
  const double b = d1x * d2x + d1y * d2y + d1z * d2z;
  const double c = d1x * rx + d1y * ry + d1z * rz;
  const double f = d2x * rx + d2y * ry + d2z * rz;
  const bool point1 = a <= kDegenerateSq;
  const bool point2 = e <= kDegenerateSq;
  const double denom = std::max(0.0, a * e - b * b);
  const bool skew = denom > kParallelRel * a * e;
  const double s_line = clamp01((b * f - c * e) / (skew ? denom : 1.0));
  double s0 = skew ? s_line : 0.0;
  s0 = point2 ? clamp01(-c * inv_a) : s0;
  s0 = point1 ? 0.0 : s0;
  const double t_free = (b * s0 + f) * inv_e;  // 0 when the second core is a point
  const double t = clamp01(t_free);
  const double s_low = clamp01(-c * inv_a);        // s for t clamped to 0 (0 for a point)
  const double s_high = clamp01((b - c) * inv_a);  // s for t clamped to 1
  const double s = t_free < 0.0 ? s_low : (t_free > 1.0 ? s_high : s0);
  const double wx = rx + s * d1x - t * d2x;
  const double wy = ry + s * d1y - t * d2y;
  const double wz = rz + s * d1z - t * d2z;
  return wx * wx + wy * wy + wz * wz;
}

// The loops take every array as a __restrict parameter (GCC honours restrict on parameters,
// not on locals): without it the vectoriser gives up on the run-time alias checks.
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void pairMinimumLoop(
    const double* __restrict ax, const double* __restrict ay, const double* __restrict az,
    const double* __restrict ux, const double* __restrict uy, const double* __restrict uz,
    const double* __restrict ua, const double* __restrict ia, const double* __restrict cx,
    const double* __restrict cy, const double* __restrict cz, const double* __restrict vx,
    const double* __restrict vy, const double* __restrict vz, const double* __restrict ve,
    const double* __restrict ie, double radius_sum, int n, double* __restrict dmin) {
  for (int i = 0; i < n; ++i) {
    const double sq = coreDistanceSq(ax[i], ay[i], az[i], ux[i], uy[i], uz[i], ua[i], ia[i], cx[i],
                                     cy[i], cz[i], vx[i], vy[i], vz[i], ve[i], ie[i]);
    dmin[i] = std::min(dmin[i], std::sqrt(sq) - radius_sum);
  }
}

__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void prepareLoop(
    const double* __restrict ax, const double* __restrict ay, const double* __restrict az,
    const double* __restrict bx, const double* __restrict by, const double* __restrict bz, int n,
    double* __restrict dx, double* __restrict dy, double* __restrict dz, double* __restrict len_sq,
    double* __restrict inv_len_sq) {
  for (int i = 0; i < n; ++i) {
    const double x = bx[i] - ax[i], y = by[i] - ay[i], z = bz[i] - az[i];
    const double l2 = x * x + y * y + z * z;
    dx[i] = x;
    dy[i] = y;
    dz[i] = z;
    len_sq[i] = l2;
    inv_len_sq[i] = inverseLengthSq(l2);
  }
}

__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void extensionLoop(
    const double* __restrict ax, const double* __restrict ay, const double* __restrict az,
    const double* __restrict bx, const double* __restrict by, const double* __restrict bz,
    double extension, int n, double* __restrict ex, double* __restrict ey, double* __restrict ez) {
  for (int i = 0; i < n; ++i) {
    const double dx = bx[i] - ax[i], dy = by[i] - ay[i], dz = bz[i] - az[i];
    const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double ratio = extension / (len > 0.0 ? len : 1.0);  // unconditional: see above
    const double scale = len > 0.0 ? ratio : 0.0;
    ex[i] = bx[i] + scale * dx;
    ey[i] = by[i] + scale * dy;
    ez[i] = bz[i] + scale * dz;
  }
}

__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void linearLoop(
    double x0, const double* __restrict J, int nz, const double* __restrict z, int ld, int n,
    double* __restrict x) {
  for (int i = 0; i < n; ++i) x[i] = x0;
  for (int j = 0; j < nz; ++j) {
    const double g = J[j];
    const double* zj = z + static_cast<std::size_t>(j) * ld;
    for (int i = 0; i < n; ++i) x[i] += g * zj[i];
  }
}

__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void affineLoop(
    double mx, double my, double mz, double l00, double l01, double l02, double l10, double l11,
    double l12, double l20, double l21, double l22, const double* __restrict z0,
    const double* __restrict z1, const double* __restrict z2, double radius, int n,
    double* __restrict x, double* __restrict y, double* __restrict z) {
  const double radius_sq = radius * radius;
  for (int i = 0; i < n; ++i) {
    const double r2 = z0[i] * z0[i] + z1[i] * z1[i] + z2[i] * z2[i];
    const double s = r2 > radius_sq ? radius / std::sqrt(r2) : 1.0;
    const double a = s * z0[i], b = s * z1[i], c = s * z2[i];
    x[i] = mx + (l00 * a + l01 * b + l02 * c);
    y[i] = my + (l10 * a + l11 * b + l12 * c);
    z[i] = mz + (l20 * a + l21 * b + l22 * c);
  }
}

__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void squaredNormLoop(
    const double* __restrict z, int nz, int ld, int n, double* __restrict acc) {
  for (int i = 0; i < n; ++i) acc[i] = 0.0;
  for (int j = 0; j < nz; ++j) {
    const double* zj = z + static_cast<std::size_t>(j) * ld;
    for (int i = 0; i < n; ++i) acc[i] += zj[i] * zj[i];
  }
}

__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void displacementLoop(
    const double* __restrict x, const double* __restrict y, const double* __restrict z, double cx,
    double cy, double cz, int n, double* __restrict sq) {
  for (int i = 0; i < n; ++i) {
    const double dx = x[i] - cx, dy = y[i] - cy, dz = z[i] - cz;
    sq[i] = dx * dx + dy * dy + dz * dz;
  }
}

// Largest of n values ≥ 0: eight running maxima (one vector), then the remainder.
double largestOf(const double* v, int n) {
  double part[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  int i = 0;
  for (; i + 8 <= n; i += 8)
    for (int l = 0; l < 8; ++l) part[l] = std::max(part[l], v[i + l]);
  double m = 0.0;
  for (; i < n; ++i) m = std::max(m, v[i]);
  for (double p : part) m = std::max(m, p);
  return m;
}

// out[k] = the largest of v over trials k·kChunkTrials … (k + 1)·kChunkTrials − 1 (< n);
// returns the number of chunks.
int chunkLargest(const double* v, int n, double* out) {
  int k = 0;
  for (int start = 0; start < n; start += kChunkTrials, ++k)
    out[k] = largestOf(v + start, std::min(kChunkTrials, n - start));
  return k;
}

}  // namespace

void affineDraws(const Vec3& mean, const Mat3& L, const double* z0, const double* z1,
                 const double* z2, double radius, int n, double* x, double* y, double* z) {
  affineLoop(mean.x(), mean.y(), mean.z(), L(0, 0), L(0, 1), L(0, 2), L(1, 0), L(1, 1), L(1, 2),
             L(2, 0), L(2, 1), L(2, 2), z0, z1, z2, radius, n, x, y, z);
}

double largestSquaredNorm(const double* z, int nz, int ld, int n, double* chunk_largest_sq) {
  constexpr int kChunk = 256;
  assert(n <= kChunk);
  double acc[kChunk];
  squaredNormLoop(z, nz, ld, n, acc);
  if (chunk_largest_sq) chunkLargest(acc, n, chunk_largest_sq);
  return largestOf(acc, n);
}

double largestDisplacement(const double* x, const double* y, const double* z, const Vec3& c, int n,
                           double* chunk_largest) {
  constexpr int kChunk = 256;
  assert(n <= kChunk);
  double sq[kChunk];
  displacementLoop(x, y, z, c.x(), c.y(), c.z(), n, sq);
  if (chunk_largest) {
    const int chunks = chunkLargest(sq, n, chunk_largest);
    for (int k = 0; k < chunks; ++k) chunk_largest[k] = std::sqrt(chunk_largest[k]);
  }
  return std::sqrt(largestOf(sq, n));
}

void prepareCore(const SegmentBlock& segment, int n, double* dx, double* dy, double* dz,
                 double* len_sq, double* inv_len_sq) {
  prepareLoop(segment.ax, segment.ay, segment.az, segment.bx, segment.by, segment.bz, n, dx, dy, dz,
              len_sq, inv_len_sq);
}

void accumulatePairMinimum(const CoreBlock& c1, const CoreBlock& c2, double radius_sum, int n,
                           double* dmin) {
  pairMinimumLoop(c1.ax, c1.ay, c1.az, c1.dx, c1.dy, c1.dz, c1.len_sq, c1.inv_len_sq, c2.ax, c2.ay,
                  c2.az, c2.dx, c2.dy, c2.dz, c2.len_sq, c2.inv_len_sq, radius_sum, n, dmin);
}

void extensionEnds(const SegmentBlock& ab, double extension, int n, double* ex, double* ey,
                   double* ez) {
  extensionLoop(ab.ax, ab.ay, ab.az, ab.bx, ab.by, ab.bz, extension, n, ex, ey, ez);
}

void linearEndpoint(double x0, const double* J, int nz, const double* z, int ld, int n, double* x) {
  linearLoop(x0, J, nz, z, ld, n, x);
}

double segmentDistance(const Vec3& a1, const Vec3& b1, const Vec3& a2, const Vec3& b2) {
  const Vec3 d1 = b1 - a1;
  const Vec3 d2 = b2 - a2;
  const double a = d1.x() * d1.x() + d1.y() * d1.y() + d1.z() * d1.z();
  const double e = d2.x() * d2.x() + d2.y() * d2.y() + d2.z() * d2.z();
  return std::sqrt(coreDistanceSq(a1.x(), a1.y(), a1.z(), d1.x(), d1.y(), d1.z(), a,
                                  inverseLengthSq(a), a2.x(), a2.y(), a2.z(), d2.x(), d2.y(),
                                  d2.z(), e, inverseLengthSq(e)));
}

}  // namespace sepmon::monitor::pmu
